# Paper case a with a 1 kg payload at the flange from the start (the robot's gravity model does not know it).
scenario:
  name: joint_space_payload
  duration_s: 8.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 1.0
  payload_attach_time_s: 0.0
