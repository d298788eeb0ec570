# Paper case a with a payload, a push during the transient and joint-velocity noise: where do the
# guarantees (settled by T, error within tolerance after T, no limit crossed, no chatter) still hold?
#   sit-sweep config/sweeps/case_a_robustness.yaml --out results/sweep      (5 x 7 x 5 = 175 runs)
sweep:
  name: case_a_robustness
  base: ../experiments/joint_space.yaml
  controller: sit
  sampling: grid
  repeats: 1
  scaling_runs: 12       # timed on 1 worker, then on all: summary.json scaling_vs_one_worker
overrides:
  scenario:
    duration_s: 5.0      # T = 4 s: the last second is judged; a short run keeps the sweep to minutes
  plant:
    wrench_pulses: [{start_s: 2.0, duration_s: 0.3, force_n: [0.0, 0.0, 0.0]}]   # mid-transient push
axes:
  - key: plant.payload_mass_kg
    label: payload [kg]
    values: [0.0, 0.75, 1.5, 2.25, 3.0]
  - key: plant.wrench_pulses[0].force_n[0]
    label: push along x for 0.3 s [N]
    values: [0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0]
  - key: plant.dq_noise_std_rad_s
    label: dq noise std [rad/s]
    values: [0.0, 0.001, 0.002, 0.005, 0.01]
verdict:
  settle_by_s: T                          # settle_time_s <= T (never settled fails)
  max_err_after_T: tolerance              # the scenario's tolerance, 0.01 rad
  max_pos_violation_rad: 0.0
  max_vel_violation_rad_s: 0.0
  max_saturation_fraction_after_T: 0.05   # no chatter: at most 5 % of the ticks after T saturated
  max_rate_limited_fraction_after_T: 0.05 # ... or rate-limited
