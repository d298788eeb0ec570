"""The bridge node's parameters (sim_bridge.bridge_node): the simulated FR3 behind franka_ros2's topics.

ParamSpecs like the controller's (sit_controller.core.config); sit_controller.ros.params declares
and reads them. No rclpy import: the table is data.
"""
from __future__ import annotations

import math

from sit_controller.core.config import ParamSpec
from sit_controller.models import HOME_Q, JOINT_NAMES

_WIRING = 'topics, mode and loop wiring are fixed for the node lifetime; remap or restart'
_BUILT_AT_START = 'the simulated robot is built at start-up; edit the parameter file and restart'

BRIDGE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('mode', 'string', 'lockstep',
              'lockstep: publish state k, wait for its command (deterministic); realtime: wall-clock 1 kHz, '
              'zero-order hold', choices=('lockstep', 'realtime'), read_only_reason=_WIRING),
    ParamSpec('state_topic', 'string', '/franka/joint_states', 'sensor_msgs/JointState output at 1 kHz',
              read_only_reason=_WIRING),
    ParamSpec('command_topic', 'string', '/effort_controller/commands',
              'std_msgs/Float64MultiArray effort input (Nm beyond gravity), fr3_joint1..7 order',
              read_only_reason=_WIRING),
    ParamSpec('arm_prefix', 'string', '', "prefix of the published joint names, e.g. 'left_'",
              read_only_reason=_WIRING),
    ParamSpec('lockstep_timeout_s', 'double', 1.0,
              'lockstep: wall time (s) to wait for the answer to a state before stepping with the held '
              'command (counted as a miss)', 1e-4, 60.0),
    ParamSpec('comms_loss_ticks', 'integer', 20,
              'realtime: consecutive ticks without a new command after which the robot stops '
              '(communication_constraints_violation)', 1, 100000, read_only_reason=_WIRING),
    ParamSpec('duration_s', 'double', 0.0, 'simulated time (s) after which stepping stops; 0 = run forever',
              0.0, 1e6, read_only_reason=_BUILT_AT_START),
    ParamSpec('diagnostics_period_s', 'double', 0.5, 'period of /diagnostics (s, wall clock)', 0.05, 60.0,
              read_only_reason=_WIRING),
    ParamSpec('initial_q_rad', 'double_array', [float(v) for v in HOME_Q], 'initial joint positions (rad)',
              -2 * math.pi, 2 * math.pi, length=(len(JOINT_NAMES),), read_only_reason=_BUILT_AT_START),
    ParamSpec('gravity_compensation', 'bool', True,
              'add gravity compensation like the real robot (commands are torques beyond gravity)',
              read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_mass_kg', 'double', 0.0, 'payload at the flange (kg), unknown to gravity compensation',
              0.0, 20.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_attach_time_s', 'double', 0.0, 'simulated time (s) at which the payload attaches',
              0.0, 1e6, read_only_reason=_BUILT_AT_START),
    ParamSpec('q_noise_std_rad', 'double', 0.0, 'std of Gaussian noise on measured positions (rad)', 0.0, 1.0,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('dq_noise_std_rad_s', 'double', 0.0, 'std of Gaussian noise on measured velocities (rad/s)',
              0.0, 10.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('seed', 'integer', 0, 'seed of the measurement noise', 0, 2**31 - 1,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.start_s', 'double_array', [], 'start (s) of each flange wrench pulse', 0.0, 1e6,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.duration_s', 'double_array', [], 'duration (s) of each pulse', 0.0, 1e6,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.force_n', 'double_array', [],
              'world-frame force (N) of each pulse, 3 values per pulse (empty = no force)', -1e4, 1e4,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.torque_nm', 'double_array', [],
              'world-frame torque (Nm) of each pulse, 3 values per pulse (empty = no torque)', -1e4, 1e4,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('suspended_load_mass_kg', 'double', 0.0, 'load hanging from the flange on a cable (kg); 0 = none',
              0.0, 50.0, read_only_reason=_BUILT_AT_START),
    ParamSpec('cable_length_m', 'double', 0.3, 'length of the suspended load\'s cable (m)', 0.01, 5.0,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('clock_every_ticks', 'integer', 1,
              '/clock is published every this many ticks (1 = every step); a controller on use_sim_time '
              'needs it only for its stale-state check, and each /clock message wakes its executor',
              1, 1000, read_only_reason=_WIRING),
    ParamSpec('results_path', 'string', '',
              "JSON file written when stepping ends and at exit with the loop statistics (latency state -> "
              "command, command rate and period, deadline misses, CPU time); '' = none",
              read_only_reason=_WIRING),
)
