# Paper case c: task-space point-to-point (Cartesian quintic over 3 s) lifting a 2.0 kg load on a
# 0.3 m cable. The load starts resting on a support plate 0.27 m below the flange (cable slack); the
# cable goes tight during the motion (about t = 0.8 s, the paper reports about 1.2 s) and the load
# hangs, swinging, for the rest of the run. z axis vertical, joints 3 and 7 as in case b; T = 4 s, the
# flange starting 0.1 m from the quintic's start. The controller does not know the load.
scenario:
  name: task_space_suspended_2kg
  duration_s: 8.0
  tolerance: {position_m: 0.005, posture: 0.005, joints_rad: 0.005}   # per task, each in its own unit
  initial_position_offset_m: [-0.06, 0.0, 0.08]
  seed: 0
controller:
  params_file: ../controller_task_space.yaml
  parameters:
    tbg:
      T_s: [4.0]
    reference:
      position:
        type: quintic
        start_m: [0.40, -0.20, 0.45]
        goal_m: [0.45, 0.25, 0.70]
        duration_s: 3.0
plant:
  gravity_compensation: true
  suspended_load_mass_kg: 2.0
  cable_length_m: 0.3
