"""The ROS 2 side of the controller: the rclpy node and everything it needs to talk to the middleware
(the 1 kHz loop, CDR, state judgement, parameters, telemetry layout, thread priorities). The control
math is in sit_controller.core; nothing here computes a torque."""
