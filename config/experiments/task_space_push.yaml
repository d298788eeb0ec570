# Case b (T = 1.5 s) with flange pushes: 70 N during the transient, then 100 N and 150 N for 0.3 s and
# 40 N held for 2 s after T. The 150 N push is along (1, 0, -1) / sqrt 2, where the static joint torque
# J^T F stays below half of tau_max (along x it would need 16 Nm on joint 6, whose limit is 12 Nm).
scenario:
  name: task_space_push
  duration_s: 9.5
  tolerance: {position_m: 0.002, posture: 0.002, joints_rad: 0.002}   # per task, each in its own unit (as case b)
  initial_position_offset_m: [0.0, 0.0, 0.26]
  seed: 0
controller:
  params_file: ../controller_task_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
  wrench_pulses:
    - {start_s: 0.5, duration_s: 0.3, force_n: [70.0, 0.0, 0.0]}
    - {start_s: 2.5, duration_s: 0.3, force_n: [0.0, 100.0, 0.0]}
    - {start_s: 4.0, duration_s: 0.3, force_n: [106.1, 0.0, -106.1]}
    - {start_s: 5.5, duration_s: 2.0, force_n: [0.0, 0.0, -40.0]}
