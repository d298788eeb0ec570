# Measurement noise as on a real FR3 (q 2e-4 rad, dq 5e-3 rad/s, Gaussian per tick, seeded).
# Paper case a: joint-space quintic from home, every joint 30 degrees off the reference, T = 4 s.
scenario:
  name: joint_space_noise
  duration_s: 8.0
  tolerance: 0.01
  initial_offset_deg: 30.0
  seed: 0
controller:
  params_file: ../controller_joint_space.yaml
plant:
  gravity_compensation: true
  payload_mass_kg: 0.0
  q_noise_std_rad: 0.0002
  dq_noise_std_rad_s: 0.005
