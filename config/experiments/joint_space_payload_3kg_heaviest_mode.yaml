# Case a with the rated 3 kg to the posture of the heaviest mode of M^-1 G with that payload (the argmax of
# gain_bounds.heaviest_mode_inertia over its postures at the shipped G: 7.50 kg m^2), with 3 ticks of command
# delay (one past the declared worst case) and none of the model's friction left by the robot's compensation.
scenario:
  name: joint_space_payload_3kg_heaviest_mode
  duration_s: 8.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
  parameters:
    reference:
      goal_rad: [1.7079, 0.8999, -0.007, -0.4513, -0.0716, 2.4662, -0.1789]
plant:
  gravity_compensation: true
  payload_mass_kg: 3.0
  payload_attach_time_s: 0.0
  command_delay_ticks: 3
  friction_residual_fraction: 0.0
