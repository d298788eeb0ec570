# Paper case a under payload, a push during the transient and velocity noise: where do the
# guarantees (settle by T, error after T, limits, no chatter) still hold?
# sit-sweep config/sweeps/case_a_robustness.yaml --out results/sweep   (5 x 6 x 4 = 120 runs)
sweep:
  name: case_a_robustness
  base: ../experiments/joint_space.yaml
  controller: sit
  sampling: grid
  repeats: 1
  scaling_runs: 8        # measured on 1 worker, then on all: summary.json scaling_vs_one_worker
overrides:
  scenario:
    duration_s: 5.0      # T = 4 s: 1 s after T is judged; a short run keeps the sweep a few minutes
  plant:
    wrench_pulses: [{start_s: 2.0, duration_s: 0.3, force_n: [0.0, 0.0, 0.0]}]   # mid-transient push
axes:
  - key: plant.payload_mass_kg
    label: payload [kg]
    values: [0.0, 0.75, 1.5, 2.25, 3.0]
  - key: plant.wrench_pulses[0].force_n[0]
    label: push along x for 0.3 s [N]
    values: [0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
  - key: plant.dq_noise_std_rad_s
    label: dq noise std [rad/s]
    values: [0.0, 0.002, 0.005, 0.01]
verdict:
  settle_by_s: T
  max_err_after_T: tolerance
  max_pos_violation_rad: 0.0
  max_vel_violation_rad_s: 0.0
  max_saturation_fraction_after_T: 0.05
  max_rate_limited_fraction_after_T: 0.05
