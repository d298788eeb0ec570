# The property search over the whole accepted set (issue 30; docs/sweep.md): every run draws its own gain set
# from the accepted set on its worker (sampling: accepted_set, core.accepted_set.draw_accepted_gains: every
# live gain in its table range and inside the coupled checks; the rated disturbance and the limits as shipped),
# in joint space (case a, T = 4 s) and in task space (case b, T = 1.5 s), with 0 to limits.worst_case_delay_ticks
# (2) ticks of the stack's delay, under the push set: 70, 100 and 150 N for 0.3 s in the transient (at 0.6 s)
# and after T (at 5 s), then 40 N held for 2 s (from 6.5 s), in six directions at the flange. A push is capped at
# its direction's reach, the force whose static joint torque J^T F is 75 % of tau_max on some joint at the push
# postures of either base: 84 N along x, 95 N along y, 123 N along x - z (the wrist's 12 Nm binds along x and y).
# Past it no controller holds the arm: a push released while the robot holds it at tau_p leaves the joint a
# torque that the 1000 Nm/s rate limit takes tau_p / dtau_max to remove, a speed tau_p^2 / (2 dtau_max M) (at
# 91 % of tau_max on joint 2, 148 N along x - z, 3.3 rad/s against its 2.62 limit, whatever the gains).
# Pass: no position or velocity limit crossed.
#   sit-sweep config/sweeps/accepted_set_pushes.yaml --out results/accepted_set_pushes
#   (2 bases x 14 pushes x 3 delays x 25 draws = 2100 runs, each its own accepted gain set)
sweep:
  name: accepted_set_pushes
  base: [../experiments/joint_space_push.yaml, ../experiments/task_space_push.yaml]
  sampling: accepted_set
  samples: 25
  seed: 30
  heatmap_bins: 6
overrides:
  scenario: {duration_s: 9.5}
axes:
  - key: plant.command_delay_ticks
    label: command delay [ticks]
    values: [0, 1, 2]
  - key: plant.wrench_pulses
    label: push (transient, after T, held)
    labels: [
      '70 N along +x', '84 N along +x', '70 N along -x', '84 N along -x',
      '70 N along +y', '95 N along +y', '70 N along -y', '95 N along -y',
      '70 N along +(x-z)', '100 N along +(x-z)', '123 N along +(x-z)', '70 N along -(x-z)',
      '100 N along -(x-z)', '123 N along -(x-z)']
    values:
      - [{start_s: 0.6, duration_s: 0.3, force_n: [70.0, 0.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [70.0, 0.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [40.0, 0.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [84.0, 0.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [84.0, 0.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [40.0, 0.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [-70.0, 0.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [-70.0, 0.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [-40.0, 0.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [-84.0, 0.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [-84.0, 0.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [-40.0, 0.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [0.0, 70.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [0.0, 70.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [0.0, 40.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [0.0, 95.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [0.0, 95.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [0.0, 40.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [0.0, -70.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [0.0, -70.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [0.0, -40.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [0.0, -95.0, 0.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [0.0, -95.0, 0.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [0.0, -40.0, 0.0]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [49.5, 0.0, -49.5]}, {start_s: 5.0, duration_s: 0.3, force_n: [49.5, 0.0, -49.5]},
         {start_s: 6.5, duration_s: 2.0, force_n: [28.3, 0.0, -28.3]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [70.7, 0.0, -70.7]}, {start_s: 5.0, duration_s: 0.3, force_n: [70.7, 0.0, -70.7]},
         {start_s: 6.5, duration_s: 2.0, force_n: [28.3, 0.0, -28.3]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [87.0, 0.0, -87.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [87.0, 0.0, -87.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [28.3, 0.0, -28.3]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [-49.5, 0.0, 49.5]}, {start_s: 5.0, duration_s: 0.3, force_n: [-49.5, 0.0, 49.5]},
         {start_s: 6.5, duration_s: 2.0, force_n: [-28.3, 0.0, 28.3]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [-70.7, 0.0, 70.7]}, {start_s: 5.0, duration_s: 0.3, force_n: [-70.7, 0.0, 70.7]},
         {start_s: 6.5, duration_s: 2.0, force_n: [-28.3, 0.0, 28.3]}]
      - [{start_s: 0.6, duration_s: 0.3, force_n: [-87.0, 0.0, 87.0]}, {start_s: 5.0, duration_s: 0.3, force_n: [-87.0, 0.0, 87.0]},
         {start_s: 6.5, duration_s: 2.0, force_n: [-28.3, 0.0, 28.3]}]
verdict:
  max_pos_violation_rad: 0.0
  max_vel_violation_rad_s: 0.0
