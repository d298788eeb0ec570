# Controller node parameters, joint space (standard ROS 2 form: ros2 run ... --params-file).
/**:   # every node name and namespace (e.g. -r __ns:=/left): the file is for one node; pass it to that one
  ros__parameters:
    joint_names: [fr3_joint1, fr3_joint2, fr3_joint3, fr3_joint4, fr3_joint5, fr3_joint6, fr3_joint7]
    control_period_s: 0.001
    gains:
      # Tuning (docs/theory.md, tuning): near zeta = 0 the law is a PD with damping 4 rho G / omega and
      # stiffness K times that: 38.5 Nm s/rad and 964 Nm/rad on joints 1-4. rho inside its admissible range
      # [0.67, 6.13] (the sampled loop with the filter, the rate limiter's lag, the estimate and 2 ticks of
      # declared delay, every mode down to the rated payload's heaviest); G_5, G_6 between the disturbance
      # authority and the input check, d_max_i <= c_max G_i omega <= 0.95 tau_max_i - d_max_i - f_c,i (12 Nm on the
      # wrist: H_5 = 5.3 Nm in [4.8, 5.8]); the breach damping 55 Nm s/rad on joints 1-4 (>= tau_max / dq_max = 33).
      K: [25.0, 25.0, 25.0, 25.0, 25.0, 25.0, 25.0]
      rho: 5.3
      omega: 0.55
      alpha: 0.01
      beta: 50.0
      joint_scale: [1.0, 1.0, 1.0, 1.0, 0.175, 0.18, 0.15]
    barrier:
      min_margin_fraction: 0.02
    disturbance_estimate:
      # d_hat: the integral of the law's torque direction at omega_d c_0 = 4 x 38.5 Nm s/rad per s, i.e.
      # integral action at 4 1/s on the law's stiffness; rejects the payload and the friction left; inside its
      # discrete bound 4.26 1/s at these gains (docs/theory.md, disturbance estimate)
      rate: 4.0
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
      T_s: [4.0]
    reference:
      type: quintic
      start_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
      goal_rad: [0.4, -0.5, -0.4, -1.95, 0.5, 1.95, 1.25]
      duration_s: 5.0
