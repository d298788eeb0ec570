# Case a with flange pushes during the prescribed-time transient (T = 4 s): 150 N and 100 N for 0.3 s,
# then 40 N held for 2 s across T. The error must be back within tolerance at most T after the last push.
scenario:
  name: joint_space_push_transient
  duration_s: 9.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
  wrench_pulses:
    - {start_s: 1.0, duration_s: 0.3, force_n: [150.0, 0.0, 0.0]}
    - {start_s: 2.0, duration_s: 0.3, force_n: [0.0, 100.0, 0.0]}
    - {start_s: 2.6, duration_s: 2.0, force_n: [0.0, 0.0, -40.0]}
