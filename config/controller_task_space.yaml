# Controller node parameters, task space (paper case b; standard ROS 2 form: --params-file).
# Stack x = [p (3, m); [r31, r32] (2); q3, q7 (2, rad)] of the flange: 7 components, W = J^-1 (damped
# near singularities). Tuning: docs/theory-task-space.md.
/**:   # every node name and namespace (e.g. -r __ns:=/left): the file is for one node; pass it to that one
  ros__parameters:
    joint_names: [fr3_joint1, fr3_joint2, fr3_joint3, fr3_joint4, fr3_joint5, fr3_joint6, fr3_joint7]
    control_period_s: 0.001
    gains:
      # Tuning (docs/theory-task-space.md): near zeta = 0 the law is a PD in task coordinates, damping
      # 4 rho G / omega = 40.7 Nm s/rad (joints 1-4) mapped by W, stiffness K times that; rho inside its
      # admissible range [0.65, 5.82] at this G (the wrist's G is not held to the joint-space input check,
      # which does not cover W: docs/theory.md, input feasibility).
      K: [25.0, 25.0, 25.0, 25.0, 25.0, 25.0, 25.0]
      rho: 5.6
      omega: 0.55
      alpha: 0.01
      beta: 50.0
      joint_scale: [1.0, 1.0, 1.0, 1.0, 0.4, 0.3, 0.15]
    barrier:
      min_margin_fraction: 0.02
    disturbance_estimate:
      # d_hat: integral action at 4.5 1/s on the law's stiffness (its discrete bound 4.72 at these gains):
      # rejects a load nobody modelled (case c's suspended loads; docs/theory-task-space.md)
      rate: 4.5
      # max_nm (|d_hat_i| <= d_max_i, Nm) not set: sized from the rated 3 kg payload's largest gravity torque in
      # the tight limits plus the model's Coulomb friction (1.1, 26.2, 19.0, 16.7, 4.8, 4.5, 0.2 Nm)
    friction:
      coulomb_nm: [1.137, 1.137, 1.137, 1.137, 0.763, 0.44, 0.248]   # the FR3 model file's frictionloss
    filter:
      cutoff_hz: 150.0     # low-pass on q, dq: 0.64 ms group delay; its lag is in the admissible-set check (docs/theory.md)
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
