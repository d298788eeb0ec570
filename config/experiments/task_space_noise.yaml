# Measurement noise as on a real FR3 (q 2e-4 rad, dq 5e-3 rad/s, Gaussian per tick, seeded).
# Paper case b: flange on a hypotrochoid, z axis vertical, joints 3 and 7 on q_i0 + 0.01 sin(2 pi t / 10),
# T = 1.5 s, the flange starting 0.26 m straight above the curve's start (inverse kinematics at load).
scenario:
  name: task_space_noise
  duration_s: 8.0
  tolerance: {position_m: 0.002, posture: 0.002, joints_rad: 0.002}   # per task, each in its own unit
  initial_position_offset_m: [0.0, 0.0, 0.26]
  seed: 0
controller:
  params_file: ../controller_task_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
  q_noise_std_rad: 0.0002
  dq_noise_std_rad_s: 0.005
