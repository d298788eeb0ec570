"""sit_controller: SIT-constrained adaptive barrier torque control for the Franka Research 3."""
