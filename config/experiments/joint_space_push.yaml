# Case a with flange pushes after T = 4 s (the arm at its goal): 70, 100 and 150 N for 0.3 s, then
# 40 N held for 2 s. Directions keep the static joint torque J^T F inside tau_max (150 N along x at the
# goal: 53 Nm on joint 2, 9 Nm on joint 6): a push beyond tau_max is outside every controller's reach.
scenario:
  name: joint_space_push
  duration_s: 13.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
  wrench_pulses:
    - {start_s: 5.0, duration_s: 0.3, force_n: [70.0, 0.0, 0.0]}
    - {start_s: 6.5, duration_s: 0.3, force_n: [0.0, 100.0, 0.0]}
    - {start_s: 8.0, duration_s: 0.3, force_n: [150.0, 0.0, 0.0]}
    - {start_s: 9.5, duration_s: 2.0, force_n: [0.0, 0.0, -40.0]}
