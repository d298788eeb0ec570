# The corners of the admissible set (docs/theory.md) under case a's push set (70, 100, 150 N for 0.3 s,
# 40 N for 2 s, after T) with 0-3 ticks of the stack's delay: K at its bound (25.5 1/s), rho near its bound
# for each filter (4.8: the bound is 5.67 at 100 Hz, 6.12 at 150 Hz, with K at 25.5; without a filter the input
# check refuses the shipped G at this rho), low rho; the
# declared worst-case delay is 2 ticks, 3 shows the margin beyond it.
#   sit-sweep config/sweeps/case_a_push_delay.yaml --out results/push_delay     (2 x 2 x 3 x 4 = 48 runs)
sweep:
  name: case_a_push_delay
  base: ../experiments/joint_space_push.yaml
  sampling: grid
overrides:
  controller:
    # inside the bound of every axis value, as each is checked alone; the estimate's rate inside its bound at
    # rho = 1 (gain_bounds.estimate_rate_max: 0.18 1/s at K = 25.5 and 100 Hz)
    parameters: {gains: {rho: 4.8}, disturbance_estimate: {rate: 0.15}}
axes:
  - key: controller.gains.K
    label: K [1/s] (every joint)
    values: [8.0, 25.5]
  - key: controller.gains.rho
    label: rho [Nm s/rad]
    values: [1.0, 4.8]
  - key: controller.filter.cutoff_hz
    label: filter cutoff [Hz]
    values: [100.0, 150.0, 200.0]
  - key: plant.command_delay_ticks
    label: command delay [ticks]
    values: [0, 1, 2, 3]
verdict:
  max_err_after_T: 0.2
  max_pos_violation_rad: 0.0
  max_vel_violation_rad_s: 0.0
