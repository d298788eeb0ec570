"""The controller node's pure decisions, no rclpy: supervisor (the life cycle as a state machine),
state_input (the judgement of a state message) and state_verdicts (its vocabulary), arming (what an
arming and a disarm do to the law), commanders (other publishers on the command topic). Each is
unit-tested without a ROS context; the node carries out what they return."""
