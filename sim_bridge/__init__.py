"""MuJoCo stand-in for the Franka Research 3 (no ROS import in the plant)."""
