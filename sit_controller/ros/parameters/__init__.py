"""The nodes' ROS parameters: declaration (ParamSpecs declared and read on a node), tables (the node-only
parameter tables: the controller's wiring, the guard's), live (the policy of `ros2 param set`), arguments
(--params-file checks and remaps before rcl reads them), topic (the controller's ~/parameters document).
The law's own table is sit_controller.core.parameters."""
