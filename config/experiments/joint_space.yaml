# Paper case a: joint-space quintic from home, every joint 30 degrees off the reference, T = 4 s.
scenario:
  name: joint_space
  duration_s: 8.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
