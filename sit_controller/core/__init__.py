"""The control core: pure numpy, no ROS import. Arrays in, arrays out, one step per tick."""
