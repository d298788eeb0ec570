"""What the controller and the robot (franka_ros2, or the simulated bridge) agree on, with no ROS import,
so that both sides and the benchmarks take it from one place: topics (the topic names), effort_command
(the forwarder's accept rule for a command), health (the diagnostic levels)."""
