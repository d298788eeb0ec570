# Which gains keep case a within its bounds under a 60 N push and velocity noise? K and rho drawn
# by Latin hypercube; best_gains.yaml is the largest set that passed every run it was tried in,
# ready for `controller_node --ros-args --params-file results/gains/best_gains.yaml`.
#   sit-sweep config/sweeps/case_a_gains.yaml --out results/gains           (24 x 2 x 2 = 96 runs)
sweep:
  name: case_a_gains
  base: ../experiments/joint_space.yaml
  sampling: latin_hypercube
  samples: 24
  seed: 1
  repeats: 2             # two noise seeds per point
  heatmap_bins: 6
overrides:
  scenario:
    duration_s: 5.0
  controller:   # the estimate's rate inside its bound over the whole box (estimate_rate_max: 2.85 1/s at rho 4, K 25)
    parameters: {disturbance_estimate: {rate: 0.9}}
  plant:
    dq_noise_std_rad_s: 0.002
    wrench_pulses: [{start_s: 2.0, duration_s: 0.3, force_n: [0.0, 0.0, 0.0]}]
axes:
  - key: controller.gains.K
    label: K [1/s] (every joint)
    range: [18.5, 25.0]     # from the error-in-the-margin bound at omega 0.55 (docs/theory.md, disturbance authority)
    log: true
  - key: controller.gains.rho
    label: rho [Nm s/rad]
    range: [4.0, 5.5]       # from the breach damping and the holding bound up to the input check on joint 5
    log: true
  - key: plant.wrench_pulses[0].force_n[0]
    label: push along x [N]
    values: [0.0, 60.0]
verdict:
  settle_by_s: T
  max_err_after_T: tolerance
  max_pos_violation_rad: 0.0
  max_vel_violation_rad_s: 0.0
  max_saturation_fraction_after_T: 0.05
  max_rate_limited_fraction_after_T: 0.05
