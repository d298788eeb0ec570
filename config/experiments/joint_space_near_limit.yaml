# Case a with a goal as close to the position limits as the controller accepts: joint 1 and joint 6
# constraints.reference_margin_rad (+ 1 mrad) inside their upper / lower limits, a 3 kg payload the
# robot's gravity model does not know, and 60 N flange pushes after T toward those limits (-x and -z
# toward joint 6's, +y toward joint 1's; 0.3 s each, then -x held for 1 s). A goal 5 mrad inside a
# limit is refused at start-up (the tracking deflects more than that under such a push); this one
# must never cross a limit.
scenario:
  name: joint_space_near_limit
  duration_s: 11.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
  parameters:
    reference:
      goal_rad: [2.7127, -0.5, -0.4, -1.95, 0.5, 0.5755, 1.25]
plant:
  gravity_compensation: true
  payload_mass_kg: 3.0
  payload_attach_time_s: 0.0
  wrench_pulses:
    - {start_s: 5.5, duration_s: 0.3, force_n: [-60.0, 0.0, 0.0]}
    - {start_s: 6.5, duration_s: 0.3, force_n: [0.0, 0.0, -60.0]}
    - {start_s: 7.5, duration_s: 0.3, force_n: [0.0, 60.0, 0.0]}
    - {start_s: 8.5, duration_s: 1.0, force_n: [-60.0, 0.0, 0.0]}
