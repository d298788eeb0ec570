"""sit-bench: measured figures of the control loop (benchmarks report; tests do not time)."""
