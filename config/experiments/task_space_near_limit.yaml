# Case b with its hypotrochoid moved toward the base (centre x 0.37 -> 0.2851 m) until the joint path
# that realises it (the inverse kinematics the reference check follows) folds joint 4 to 30.96 mrad of
# its lower limit at the curve's closest approaches (2.25, 9.75, 14.25 s): constraints.reference_margin_rad
# (+ 1 mrad), the closest the controller accepts. A 3 kg payload the robot's gravity model does not know,
# and 60 N flange pushes toward that limit at those approaches (along -dp/dq4 = (-0.27, 0.05, -0.96) at
# the folded pose, then -z, then along -dp/dq4 held for 1 s). The same curve 5 mrad from the limit is
# refused at arming; this one must never cross a limit.
scenario:
  name: task_space_near_limit
  duration_s: 16.5
  # per task, each in its own unit: the unknown 3 kg sags the flange 7 mm and tilts z by 0.021 unpushed
  tolerance: {position_m: 0.01, posture: 0.03, joints_rad: 0.002}
  initial_position_offset_m: [0.0, 0.0, 0.26]
  seed: 0
controller:
  params_file: ../controller_task_space.yaml
  parameters:
    reference:
      check_horizon_s: 16.5           # the whole run (the closest approaches: 2.25, 9.75 and 14.25 s)
      position:
        centre_m: [0.2851, 0.0, 0.40]
plant:
  gravity_compensation: true
  payload_mass_kg: 3.0
  payload_attach_time_s: 0.0
  wrench_pulses:
    - {start_s: 2.1, duration_s: 0.3, force_n: [-16.2, 2.8, -57.7]}
    - {start_s: 9.6, duration_s: 0.3, force_n: [0.0, 0.0, -60.0]}
    - {start_s: 13.75, duration_s: 1.0, force_n: [-16.2, 2.8, -57.7]}
