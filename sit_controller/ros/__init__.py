"""The ROS 2 side of the controller, by job: loop/ (the 1 kHz path: transport, CDR, the compiled judgement
and tick, telemetry layout, thread priorities), decisions/ (the pure rules: life cycle, state judgement,
arming, other commanders; no rclpy), robot_stop/ (the robot's stop and start through the controller
manager, the guard's rules), parameters/ (declaring, reading, live changes, --params-file checks, the
parameters topic); the nodes themselves (controller_node, command_guard, foxglove_relay) and their
shared parts (node_main, diagnostics, node_bag) stay here. The control math is in sit_controller.core;
nothing here computes a torque."""
