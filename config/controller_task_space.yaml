# Controller node parameters, task space (paper case b; standard ROS 2 form: --params-file).
# Stack x = [p (3, m); [r31, r32] (2); q3, q7 (2, rad)] of the flange: 7 components, W = J^-1 (damped
# near singularities). Tuning: docs/theory-task-space.md.
/**:   # every node name and namespace (e.g. -r __ns:=/left): the file is for one node; pass it to that one
  ros__parameters:
    joint_names: [fr3_joint1, fr3_joint2, fr3_joint3, fr3_joint4, fr3_joint5, fr3_joint6, fr3_joint7]
    control_period_s: 0.001
    gains:
      # Tuning: the joint-space gains, unchanged. Near zeta = 0 the law is a PD in task coordinates,
      # damping 4 rho G / omega = 48 (joints 1-4) mapped by W, stiffness K times that; |W| ~ 2-3 rad/m
      # on the position rows makes the position task 2-3x stiffer than a joint: 0.95 mm after T in
      # case b and 2.7 mm with the 1 kg suspended load, at <= 30 % of tau_max and |zeta| <= 0.75 omega.
      K: [25.0, 25.0, 25.0, 25.0, 25.0, 25.0, 25.0]
      rho: 6.0
      omega: 0.5
      alpha: 0.01
      beta: 50.0
      joint_scale: [1.0, 1.0, 1.0, 1.0, 0.4, 0.3, 0.15]
    barrier:
      min_margin_fraction: 0.02
    disturbance_estimate:
      # d_hat: integral action at 8 1/s on the law's stiffness, as in joint space: rejects a load nobody
      # modelled (case c's suspended loads; docs/theory-task-space.md)
      rate: 8.0
      # max_nm (|d_hat_i| <= d_max_i, Nm) not set: sized from the rated 3 kg payload's largest gravity torque in
      # the tight limits plus the model's Coulomb friction (1.1, 26.2, 19.0, 16.7, 4.8, 4.5, 0.2 Nm)
    friction:
      coulomb_nm: [1.137, 1.137, 1.137, 1.137, 0.763, 0.44, 0.248]   # the FR3 model file's frictionloss
    filter:
      cutoff_hz: 100.0     # low-pass on q, dq: 1.14 ms group delay, 20 deg lag at the 350 rad/s gain bound (docs/theory.md)
    constraints:
      kappa: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0]
      margin_c: 0.05
    tbg:
      T_s: [1.5, 1.5, 1.5]          # one horizon per task: position, posture, joints
    task:
      space: task
      frame: flange
      stack: [position, posture, joints]
      joint_subset: [3, 7]
      damping_max: 0.05
      sigma_threshold: 0.05
    reference:
      check_horizon_s: 8.0
      position:
        type: hypotrochoid
        centre_m: [0.37, 0.0, 0.40]
        plane: xy
        R_m: 0.1
        r_m: 0.06
        d_m: 0.04
        period_s: 4.0
      posture:
        goal: [0.0, 0.0]              # z axis vertical: r31 = r32 = 0
        duration_s: 1.0
      joints:
        type: sine                    # q_i0 + 0.01 sin(2 pi t / 10), q_i0 measured at arming
        amplitude_rad: [0.01]
        period_s: 10.0
