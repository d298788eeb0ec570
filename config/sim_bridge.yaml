# MuJoCo FR3 bridge (ros2 run sit_controller sim_bridge --ros-args --params-file config/sim_bridge.yaml).
/**:   # every node name and namespace (e.g. -r __ns:=/left)
  ros__parameters:
    mode: realtime            # lockstep (deterministic, waits for each command) | realtime (1 kHz wall clock)
    state_topic: /franka/joint_states
    command_topic: /effort_controller/commands
    arm_prefix: ''
    lockstep_timeout_s: 1.0   # lockstep: wait for the answering command, then step with the held one
    comms_loss_ticks: 20      # realtime: missed ticks before communication_constraints_violation
    duration_s: 0.0           # 0 = run until stopped
    diagnostics_period_s: 0.5
    initial_q_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
    gravity_compensation: true
    friction_residual_fraction: 0.0   # the robot compensates its motor friction: 0 is never kinder (1: the model's)
    payload_mass_kg: 0.0
    payload_attach_time_s: 0.0
    q_noise_std_rad: 0.0
    dq_noise_std_rad_s: 0.0
    seed: 0
    suspended_load_mass_kg: 0.0   # 0 = no suspended load
    cable_length_m: 0.3
    # wrench pulses at the flange, world frame (flat arrays, 3 values per pulse for force/torque):
    # wrench_pulses:
    #   start_s: [2.0]
    #   duration_s: [0.1]
    #   force_n: [0.0, 0.0, -20.0]
    #   torque_nm: [0.0, 0.0, 0.0]
