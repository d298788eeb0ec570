"""The control core: numpy, Pinocchio and numba-compiled per-tick kernels (core/jit.py); no ROS, no
MuJoCo import. Arrays in, arrays out, one step per tick."""
