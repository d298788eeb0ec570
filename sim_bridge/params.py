"""The bridge node's parameters (sim_bridge.bridge_node): the simulated FR3 behind franka_ros2's topics.

ParamSpecs like the controller's (sit_controller.core.param_spec); sit_controller.ros.parameters.declaration declares
and reads them. No rclpy import: the table is data, and `plant_from_parameters` the plant it describes.
"""
from __future__ import annotations

import math

import numpy as np

from sim_bridge.model import build_model
from sim_bridge.plant import Fr3Plant, WrenchPulse
from sit_controller.contract.topics import COMMAND_TOPIC, ROBOT_STATE_TOPIC, STATE_TOPIC
from sit_controller.core.param_spec import ConfigError, ParamSpec
from sit_controller.models import HOME_Q, JOINT_NAMES

_WIRING = 'topics, mode and loop wiring are fixed for the node lifetime; remap or restart'
_BUILT_AT_START = 'the simulated robot is built at start-up; edit the parameter file and restart'

# What a plant setting may be (inclusive ranges, units in the names): the bridge's parameters below and
# the scenario files (sit_controller.experiment.scenario) are checked against these tables alike.
PLANT_SETTING_RANGES = {
    'payload_mass_kg': (0.0, 20.0),            # FR3 rated payload 3 kg; more for overload tests
    'payload_attach_time_s': (0.0, 1e6),
    'q_noise_std_rad': (0.0, 0.01),            # FR3 encoders: ~1e-4 rad
    'dq_noise_std_rad_s': (0.0, 1.0),
    'suspended_load_mass_kg': (1e-3, 20.0),    # scenario: leave the key out for no load; bridge: 0 = none
    'cable_length_m': (0.05, 1.0),
    'friction_residual_fraction': (0.0, 1.0),  # 0: the robot's compensation leaves none; 1: the model's
}
WRENCH_PULSE_RANGES = {
    'start_s': (0.0, 1e6),
    'duration_s': (0.001, 1e6),                # at least one 1 ms tick, else the pulse does nothing
    'force_n': (-1000.0, 1000.0),              # per world-frame component
    'torque_nm': (-200.0, 200.0),
}

LIBFRANKA_CONTROL_DEFAULTS = {'command_cutoff_hz': 100.0, 'dtau_max_nm_s': math.inf}
"""libfranka Robot::control() defaults (kDefaultCutoffFrequency 100 Hz, limit_rate = false) as plant arguments."""

BRIDGE_PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('mode', 'string', 'lockstep',
              'lockstep: publish state k, wait for its command (deterministic); realtime: wall-clock 1 kHz, '
              'zero-order hold', choices=('lockstep', 'realtime'), read_only_reason=_WIRING),
    ParamSpec('state_topic', 'string', STATE_TOPIC, 'sensor_msgs/JointState output at 1 kHz',
              read_only_reason=_WIRING),
    ParamSpec('command_topic', 'string', COMMAND_TOPIC,
              'std_msgs/Float64MultiArray effort input (Nm beyond gravity), fr3_joint1..7 order',
              read_only_reason=_WIRING),
    ParamSpec('controller_name', 'string', 'effort_controller',
              "the forwarder's name in controller_manager/list_controllers and switch_controller (served "
              "under the node's namespace)", read_only_reason=_WIRING),
    ParamSpec('arm_prefix', 'string', '', "prefix of the published joint names, e.g. 'left_'",
              read_only_reason=_WIRING),
    ParamSpec('controller_active_at_start', 'bool', True,
              'the forwarder is active from the start (false: spawned inactive, `spawner --inactive`: the robot '
              'stays stopped, holding the arm, until switch_controller activates it)', read_only_reason=_WIRING),
    ParamSpec('lockstep_timeout_s', 'double', 1.0,
              'lockstep: wall time (s) to wait for the answer to a state before stepping with the held '
              'command (counted as a miss)', 1e-4, 60.0, read_only_reason=_WIRING),
    ParamSpec('on_command_loss', 'string', 'hold',
              'Realtime: what the robot does when commands stop, hold (the last command for ever) or reflex_stop '
              '(zero torque after comms_loss_ticks, until error recovery).',
              rationale='hold is what franka_ros2 with the JointGroupEffortController forwarder does (commands '
                        'rate-limited to 1000 Nm/s, no low-pass, as franka_hardware; make a dead controller safe '
                        'with command_guard); reflex_stop is the bare libfranka link: after comms_loss_ticks the '
                        'robot stops with communication_constraints_violation until the action '
                        "/action_server/error_recovery, commands through libfranka control()'s defaults (100 Hz "
                        'first-order low-pass, limit_rate false).',
              choices=('hold', 'reflex_stop'), read_only_reason=_WIRING),
    ParamSpec('comms_loss_ticks', 'integer', 20,
              'realtime, on_command_loss reflex_stop: consecutive ticks without a new command after which the '
              'robot stops (communication_constraints_violation)', 1, 100000, read_only_reason=_WIRING),
    ParamSpec('joint_velocity_reflex', 'bool', True,
              'stop the robot (joint_velocity_violation reflex: zero, commands refused until error recovery) when '
              'a joint breaks the FR3 position-dependent speed limit, as the robot does', read_only_reason=_WIRING),
    ParamSpec('friction_residual_fraction', 'double', 0.0,
              'share of the model joint frictionloss left after the robot\'s own motor-friction compensation tau_f '
              '(0 = fully compensated: never kinder than the robot for holding and drift; 1 = the model\'s '
              'Menagerie friction, kinder than the robot: see docs/ros.md, Sim vs robot)',
              *PLANT_SETTING_RANGES['friction_residual_fraction'], read_only_reason=_BUILT_AT_START),
    ParamSpec('robot_state_topic', 'string', ROBOT_STATE_TOPIC,
              'franka_msgs/FrankaRobotState output (robot mode, current errors, q, dq, tau_J)',
              read_only_reason=_WIRING),
    ParamSpec('robot_state_every_ticks', 'integer', 1,
              'robot_state is published every this many ticks (1 = 1 kHz, as franka_robot_state_broadcaster)',
              1, 1000, read_only_reason=_WIRING),
    ParamSpec('duration_s', 'double', 0.0, 'simulated time (s) after which stepping stops; 0 = run forever',
              0.0, 1e6, read_only_reason=_BUILT_AT_START),
    ParamSpec('diagnostics_period_s', 'double', 0.5, 'period of /diagnostics (s, wall clock)', 0.05, 60.0,
              read_only_reason=_WIRING),
    ParamSpec('initial_q_rad', 'double_array', [float(v) for v in HOME_Q], 'initial joint positions (rad)',
              -2 * math.pi, 2 * math.pi, length=(len(JOINT_NAMES),), read_only_reason=_BUILT_AT_START),
    ParamSpec('command_delay_ticks', 'integer', 1,
              'lockstep: command k acts on tick k + this (the stack\'s delay; 1 = the forwarder at its earliest, zero '
              'over the first ticks); realtime applies each command at the tick after it arrives, as '
              'controller_manager does, and ignores this', 0, 3, read_only_reason=_BUILT_AT_START),
    ParamSpec('gravity_compensation', 'bool', True,
              'add gravity compensation like the real robot (commands are torques beyond gravity)',
              read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_mass_kg', 'double', 0.0, 'payload at the flange (kg), unknown to gravity compensation',
              *PLANT_SETTING_RANGES['payload_mass_kg'], read_only_reason=_BUILT_AT_START),
    ParamSpec('payload_attach_time_s', 'double', 0.0, 'simulated time (s) at which the payload attaches',
              *PLANT_SETTING_RANGES['payload_attach_time_s'], read_only_reason=_BUILT_AT_START),
    ParamSpec('q_noise_std_rad', 'double', 0.0, 'std of Gaussian noise on measured positions (rad)',
              *PLANT_SETTING_RANGES['q_noise_std_rad'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('dq_noise_std_rad_s', 'double', 0.0, 'std of Gaussian noise on measured velocities (rad/s)',
              *PLANT_SETTING_RANGES['dq_noise_std_rad_s'], read_only_reason=_BUILT_AT_START),
    ParamSpec('seed', 'integer', 0, 'seed of the measurement noise', 0, 2**31 - 1,
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.start_s', 'double_array', [], 'start (s) of each flange wrench pulse',
              *WRENCH_PULSE_RANGES['start_s'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.duration_s', 'double_array', [], 'duration (s) of each pulse',
              *WRENCH_PULSE_RANGES['duration_s'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.force_n', 'double_array', [],
              'world-frame force (N) of each pulse, 3 values per pulse (empty = no force)',
              *WRENCH_PULSE_RANGES['force_n'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('wrench_pulses.torque_nm', 'double_array', [],
              'world-frame torque (Nm) of each pulse, 3 values per pulse (empty = no torque)',
              *WRENCH_PULSE_RANGES['torque_nm'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('suspended_load_mass_kg', 'double', 0.0, 'load hanging from the flange on a cable (kg); 0 = none',
              0.0, PLANT_SETTING_RANGES['suspended_load_mass_kg'][1], read_only_reason=_BUILT_AT_START),
    ParamSpec('cable_length_m', 'double', 0.3, 'length of the suspended load\'s cable (m)',
              *PLANT_SETTING_RANGES['cable_length_m'],
              read_only_reason=_BUILT_AT_START),
    ParamSpec('clock_every_ticks', 'integer', 1,
              '/clock is published every this many ticks (1 = every step)', 1, 1000,
              rationale='A controller on use_sim_time needs /clock only for its stale-state check, and each '
                        '/clock message wakes its executor.',
              read_only_reason=_WIRING),
    ParamSpec('results_path', 'string', '',
              "JSON file of the loop statistics (latency state -> command, command rate and period, deadline "
              "misses, CPU time), written when stepping ends and at exit; '' = none",
              read_only_reason=_WIRING),
)


def wrench_pulses(values: dict) -> list[WrenchPulse]:
    """WrenchPulse list from the flat wrench_pulses.* arrays (force/torque: 3 values per pulse or empty)."""
    starts, durations = values['wrench_pulses.start_s'], values['wrench_pulses.duration_s']
    if len(durations) != len(starts):
        raise ConfigError('wrench_pulses.duration_s', durations.tolist(), f'{len(starts)} values (one per start_s)')
    pulses = []
    vectors = {}
    for key in ('force_n', 'torque_nm'):
        flat = values[f'wrench_pulses.{key}']
        if flat.size not in (0, 3 * len(starts)):
            raise ConfigError(f'wrench_pulses.{key}', flat.tolist(), f'0 or {3 * len(starts)} values (3 per pulse)')
        vectors[key] = flat.reshape(-1, 3) if flat.size else np.zeros((len(starts), 3))
    for i, (start, duration) in enumerate(zip(starts, durations, strict=True)):
        pulses.append(WrenchPulse(float(start), float(duration), tuple(vectors['force_n'][i]),
                                  tuple(vectors['torque_nm'][i])))
    return pulses


def plant_from_parameters(values: dict) -> Fr3Plant:
    """The plant the bridge parameters describe, reset to initial_q_rad; lockstep delays commands by
    command_delay_ticks, realtime by none (the held command is the one that arrived before the tick)."""
    load_kg = values['suspended_load_mass_kg']
    model = build_model(load_kg if load_kg > 0.0 else None, values['cable_length_m'])
    plant = Fr3Plant(model=model, gravity_compensation=values['gravity_compensation'], seed=values['seed'],
                     q_noise_std_rad=values['q_noise_std_rad'], dq_noise_std_rad_s=values['dq_noise_std_rad_s'],
                     payload_mass_kg=values['payload_mass_kg'],
                     payload_attach_time_s=values['payload_attach_time_s'], wrench_pulses=wrench_pulses(values),
                     command_delay_ticks=values['command_delay_ticks'] if values['mode'] == 'lockstep' else 0,
                     friction_residual_fraction=values['friction_residual_fraction'],
                     **(LIBFRANKA_CONTROL_DEFAULTS if values['on_command_loss'] == 'reflex_stop' else {}))
    plant.reset(values['initial_q_rad'])
    return plant
