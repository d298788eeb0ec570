# Case a with the FR3's rated 3 kg at the flange (unknown to the robot's gravity model) to a goal with the arm
# stretched forward, where the payload asks 20+ Nm of joint 2: the estimate's range, sized from the rated
# payload (disturbance_estimate.max_nm empty), must hold it (docs/theory.md, input feasibility).
scenario:
  name: joint_space_payload_3kg_stretched
  duration_s: 8.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
  parameters:
    reference:
      goal_rad: [0.3, 1.1, 0.0, -0.35, 0.0, 1.5, 0.785]
plant:
  gravity_compensation: true
  payload_mass_kg: 3.0
  payload_attach_time_s: 0.0
