"""The controller's parameter table: every law parameter as a ParamSpec, shared by YAML and ROS.

`ControllerConfig.from_parameters` validates a flat {name: value} mapping against this table; the
ROS node declares exactly these parameters (with descriptors built from it); docs/parameters.md is
generated from it (`python -m sit_controller.parameter_docs`).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from sit_controller.core.param_spec import ParamSpec
from sit_controller.models import (
    DQ_MAX_RAD_S,
    DTAU_MAX_NM_S,
    JOINT_NAMES,
    Q_MAX_TIGHT_RAD,
    Q_MIN_TIGHT_RAD,
    TAU_MAX_NM,
)

N_JOINTS = 7
_N = (N_JOINTS,)
TASK_SIZES = {'position': 3, 'posture': 2, 'joints': None}   # None: len(task.joint_subset)
_LIMITS_FIXED = 'safety limits are fixed for the node lifetime; edit the parameter file and restart'
_ARMING_FIXED = 'the reference and horizons are built at start-up; edit the parameter file and restart'


def _joint_array(name, default, description, low, high, read_only_reason=None, rationale=None):
    return ParamSpec(name, 'double_array', [float(v) for v in default], description, low, high,
                     _N, read_only_reason=read_only_reason, rationale=rationale)


PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec('joint_names', 'string_array', list(JOINT_NAMES),
              'Joint names, in the order of the effort command (matched by name in JointState).',
              length=_N, read_only_reason='the joint order fixes the command layout'),
    ParamSpec('control_period_s', 'double', 0.001, 'Nominal control period (s).',
              1e-4, 0.01, read_only_reason='the rate limit per tick is derived from it',
              rationale='The torque-rate limit per tick is limits.dtau_max_nm_s * control_period_s, and the '
                        'admissible gains (K, rho, beta, filter.cutoff_hz) scale with it.'),
    # --- the law (9): tau = -rho (gamma + |D| |xi|) / (omega - |zeta|) * G W zeta
    _joint_array('gains.K', [25.0] * N_JOINTS,
                 'K (1/s): diagonal of the filtered-error gain in zeta = eps_dot + K eps.', 0.1, 500.0,
                 rationale='K dt <= 0.1: the error eps settles over at least 10 control periods '
                           '(gain_bounds.EPS_SAMPLES_MIN); K <= gain_bounds.sliding_gain_max (25.9 1/s at 2 ticks '
                           'of worst-case delay, 25.6 with the shipped friction feed-forward): the sliding loop '
                           'behind a torque reversal keeps its phase margin.'),
    ParamSpec('gains.rho', 'double', 5.3, 'rho (Nm s/rad): barrier gain scale.', 1e-6, 1e4,
              rationale='Bounded by the circle criterion of the sampled, filtered, delayed damping loop: the '
                        'coefficient may range over [4 rho / omega, c_max] with c_max >= 1.35 (4 rho / omega) '
                        '(gain_bounds.check_admissible_gains; docs/theory.md, admissible set).'),
    ParamSpec('gains.omega', 'double', 0.55, 'omega (rad/s): barrier radius that |zeta| is kept below.', 1e-4, 1e3,
              rationale='Theorem 1 bounds the tracking error by sqrt((omega / K_min)^2 + omega^2 (1 + K_max / '
                        'K_min)^2) (ControllerConfig.theorem_error_bound).'),
    ParamSpec('gains.alpha', 'double', 0.01, 'alpha (1): coupling of zeta into the constraint law (8).',
              0.0, 1e3,
              rationale="The paper's |xi| < c (alpha < c/(sqrt(2) omega)) neglects the reference acceleration "
                        'that drives xi: measured |xi| up to 0.12 in case c (docs/theory.md); the limits are kept '
                        'by the reference margin and the tracking, not by xi.'),
    ParamSpec('gains.beta', 'double', 50.0, 'beta (1/s): convergence rate of xi in the constraint law (8).',
              0.0, 1e5, rationale='beta dt <= 1 keeps the explicit Euler step of the slack monotone '
                                  '(gain_bounds.SLACK_STEP_MAX).'),
    _joint_array('gains.joint_scale', [1.0, 1.0, 1.0, 1.0, 0.175, 0.18, 0.15],
                 'G (1): positive per-joint scaling of the torque direction in tau = -c G W zeta; default '
                 'the shipped joint-space tuning.', 1e-6, 1e3,
                 rationale='Our addition (G = I is the paper): it evens the joint damping c G_i / m_i over '
                           'joints of very different inertia, and the largest input the barrier can ask, '
                           'c_max G_i omega, over joints of very different torque limits (input_bounds).'),
    ParamSpec('barrier.min_margin_fraction', 'double', 0.02,
              'Floor on omega - |zeta| as a fraction of omega (1); reaching it counts as a barrier breach.',
              1e-6, 0.5),
    # --- added to the law's torque: tau = -c G W zeta + d_hat + f_c tanh(W x_r_dot / 0.003)
    ParamSpec('disturbance_estimate.rate', 'double', 0.0,
              'omega_d (1/s): rate of the disturbance estimate d_hat added to the torque (0 = off, d_hat cleared).',
              0.0, 20.0,
              rationale="d_hat integrates the law's torque direction G W zeta with gain omega_d c_0, c_0 = 4 rho / "
                        "omega (the law at zeta = 0): integral action omega_d x the law's stiffness on eps "
                        '(docs/theory.md, disturbance estimate).'),
    ParamSpec('disturbance_estimate.max_nm', 'double_array', [],
              'Bound d_max_i of the disturbance estimate, |d_hat_i| <= d_max_i (Nm); empty = sized from the rated '
              'payload: its largest gravity torque over the tight limits plus the model\'s Coulomb friction.',
              0.0, 87.0, length=(0, N_JOINTS),
              rationale='Empty: input_bounds.rated_disturbance_nm (25.0 + 1.1 Nm on joint 2 for the rated 3 kg), so '
                        'the rated payload is held anywhere in the tight limits; the input check counts d_max in the '
                        'largest torque the law can ask (docs/theory.md, input feasibility).'),
    ParamSpec('gains.braking_rad_s2', 'double_array', [],
              'a_j (rad/s^2): the deceleration each joint is asked for when returning from far off its path: '
              'zeta = eps_dot + K phi(eps), phi linear up to |eps| = a / K^2, then the braking curve '
              'sqrt(2 a (|eps| - a / (2 K^2))) / K; empty = sized from the robot.',
              1e-3, 1e4, length=(0, N_JOINTS),
              rationale='Empty: input_bounds.braking_default_rad_s2, (tau_max_j - d_max_j - f_c,j) / max_q M_jj(q) '
                        'under the rated payload: what joint j has left against the rated disturbance in its '
                        'heaviest posture. A push the barrier cannot hold saturates the law; with the linear surface '
                        'a saturated, rate-limited return overshoots and diverged (docs/theory.md, braking '
                        'surface). In task space row i brakes at min_j a_j / |W_ji|.'),
    _joint_array('friction.coulomb_nm', [0.0] * N_JOINTS,
                 'f_c (Nm): Coulomb friction feed-forward f_c tanh(dq_d / 0.003 rad/s) at the reference joint rate, '
                 'followed at no more than f_c / 20 ms (0 = off).', 0.0, 87.0,
                 rationale="dq_d = W x_r_dot, the reference's joint rate, as Franka's examples add identified "
                           'friction; the robot compensates its motor friction itself, so only the residual belongs '
                           'here. Its rate f_c / 20 ms may take at most 10 % of limits.dtau_max_nm_s (2 Nm at '
                           '1000 Nm/s; gain_bounds.check_feedforward_rate).'),
    ParamSpec('filter.cutoff_hz', 'double', 0.0,
              'Cutoff f_c (Hz) of the first-order low-pass on the measured q and dq the law uses (0 = off).',
              0.0, 500.0,
              rationale='The phase lag is atan(f / f_c) at frequency f (docs/theory.md, noise); a cutoff is '
                        'admitted while the circle-criterion bound of the damping loop still holds with it '
                        '(gain_bounds).'),
    # --- state constraints: x_lo = max(-dq_max, kappa (q_min - q)), x_hi = min(dq_max, kappa (q_max - q))
    _joint_array('constraints.kappa', [5.0] * N_JOINTS,
                 'kappa (1/s): position-to-velocity gain of the dynamic velocity bounds.', 1e-3, 1e3,
                 rationale='x_lo = max(-dq_max, kappa (q_min - q)), x_hi = min(dq_max, kappa (q_max - q)).'),
    ParamSpec('constraints.margin_c', 'double', 0.05,
              'c (rad/s): safety margin on the dynamic velocity bounds.', 0.0, 10.0),
    ParamSpec('constraints.reference_margin_rad', 'double', 0.03,
              'm (rad): distance every reference position must keep from the position limits.', 0.0, 0.5,
              read_only_reason=_ARMING_FIXED,
              rationale='The deflection the tracking allows under a disturbance, about tau_d / (c_max G_i K_i): '
                        '60 N at the flange ~ 25 mrad with the case-a gains (docs/theory.md, state limits).'),
    ParamSpec('constraints.reference_speed_margin_rad_s', 'double', 0.05,
              "m_v (rad/s): distance every reference speed must keep from the FR3's position-dependent speed limits.",
              0.0, 0.5, read_only_reason=_ARMING_FIXED,
              rationale='The velocity error the tracking allows (docs/theory.md, position-dependent speed limits).'),
    _joint_array('limits.q_min_rad', Q_MIN_TIGHT_RAD, 'Lower joint position limits (rad).', -2 * math.pi,
                 2 * math.pi, _LIMITS_FIXED),
    _joint_array('limits.q_max_rad', Q_MAX_TIGHT_RAD, 'Upper joint position limits (rad).', -2 * math.pi,
                 2 * math.pi, _LIMITS_FIXED),
    _joint_array('limits.dq_max_rad_s', DQ_MAX_RAD_S, 'Joint speed limits (rad/s).', 1e-3, 10.0, _LIMITS_FIXED),
    _joint_array('limits.tau_max_nm', TAU_MAX_NM, 'Torque limits |u_i| <= tau_max_i (Nm).', 1e-3, 87.0,
                 _LIMITS_FIXED),
    _joint_array('limits.dtau_max_nm_s', DTAU_MAX_NM_S, 'Torque-rate limits (Nm/s).', 1.0, 1000.0, _LIMITS_FIXED),
    ParamSpec('limits.worst_case_delay_ticks', 'integer', 2,
              'Ticks between a state and the tick its command acts on that the admissible gains must survive.',
              0, 3, read_only_reason=_LIMITS_FIXED,
              rationale='The forwarder gives 1 tick, 2 when a cycle misses its deadline (docs/theory.md, '
                        'admissible set).'),
    # --- TBG horizons and reference
    ParamSpec('tbg.T_s', 'double_array', [4.0],
              'Prescribed settling times T_i (s), one for all components or one per task.', 0.01, 3600.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.type', 'string', 'quintic',
              'Joint reference: quintic (start -> goal in duration_s) or hold (stay at start).',
              choices=('quintic', 'hold'), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.start_rad', 'double_array', [],
              'Reference start (rad); empty = the measured position at arming.', -2 * math.pi, 2 * math.pi,
              length=(0, N_JOINTS), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.goal_rad', 'double_array', [], 'Reference goal (rad); empty = the start.',
              -2 * math.pi, 2 * math.pi, length=(0, N_JOINTS), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.duration_s', 'double', 4.0, 'Duration of the quintic from start to goal (s).',
              0.01, 3600.0, read_only_reason=_ARMING_FIXED),
    # --- task space (task.space = task): x = [f_1(q); ...; f_k(q)] with sum of task sizes = 7
    ParamSpec('task.space', 'string', 'joint',
              'Control space: joint (x = q, the reference.* joint quintic) or task (the stack task.stack '
              'with the reference.position/posture/joints.* references).',
              choices=('joint', 'task'), read_only_reason=_ARMING_FIXED),
    ParamSpec('task.frame', 'string', 'flange', 'Frame of the position and posture tasks (a frame of the model file).',
              read_only_reason=_ARMING_FIXED),
    ParamSpec('task.stack', 'string_array', list(TASK_SIZES),
              'Task types in stack order, sizes summing to 7: position (3, m), posture (2, [r31, r32] '
              'of the frame rotation), joints (one per joint of task.joint_subset, rad).',
              choices=tuple(TASK_SIZES), read_only_reason=_ARMING_FIXED),
    ParamSpec('task.joint_subset', 'integer_array', [3, 7], 'Joints of the joints task (1-based joint numbers).',
              1, N_JOINTS, read_only_reason=_ARMING_FIXED),
    ParamSpec('task.damping_max', 'double', 0.05, 'lambda_max (1): largest damping of the task-space inverse W.',
              0.0, 1.0, read_only_reason=_ARMING_FIXED,
              rationale='W = J^T (J J^T + lambda^2 I)^-1 with lambda^2 = lambda_max^2 (1 - (sigma_min / '
                        'sigma_0)^2) while sigma_min < sigma_0, else W = J^-1.'),
    ParamSpec('task.sigma_threshold', 'double', 0.05,
              'sigma_0 (1): smallest singular value of J below which W is damped.', 1e-6, 10.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.check_horizon_s', 'double', 10.0,
              'Horizon (s) over which a task-space reference must be reachable before arming.',
              0.01, 3600.0, read_only_reason=_ARMING_FIXED,
              rationale='Before arming, the stacked reference is followed by inverse kinematics over [0, this] s '
                        'and refused unless reachable inside the joint position and speed limits (Assumption 2).'),
    ParamSpec('reference.position.type', 'string', 'hold',
              'Position task reference: hypotrochoid, quintic (start_m -> goal_m in duration_s) or hold.',
              choices=('hypotrochoid', 'quintic', 'hold'), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.start_m', 'double_array', [],
              'Quintic start (m, world); empty = the measured frame position at arming.', -2.0, 2.0,
              length=(0, 3), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.goal_m', 'double_array', [],
              'Quintic goal (m, world); empty = the start.', -2.0, 2.0, length=(0, 3), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.duration_s', 'double', 4.0, 'Duration of the Cartesian quintic (s).',
              0.01, 3600.0, read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.centre_m', 'double_array', [],
              'Hypotrochoid centre (m, world); empty = placed so that the curve starts at the measured position.',
              -2.0, 2.0, length=(0, 3), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.plane', 'string', 'xy', 'Hypotrochoid plane (world axes).',
              choices=('xy', 'yz', 'xz'), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.R_m', 'double', 0.1, 'Hypotrochoid fixed-circle radius R (m).', 1e-4, 1.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.r_m', 'double', 0.06, 'Hypotrochoid rolling-circle radius r (m).', 1e-4, 1.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.d_m', 'double', 0.04, 'Hypotrochoid pen distance d from the rolling centre (m).',
              0.0, 1.0, read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.position.period_s', 'double', 8.0, 'Hypotrochoid period P of theta = 2 pi t / P (s).',
              0.1, 3600.0, read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.posture.goal', 'double_array', [0.0, 0.0],
              'Posture goal [r31, r32] (1) reached in reference.posture.duration_s; [0, 0] = z axis vertical, '
              'empty = hold the measured posture.', -1.0, 1.0, length=(0, 2), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.posture.duration_s', 'double', 1.0, 'Duration of the posture quintic (s).',
              0.01, 3600.0, read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.type', 'string', 'sine',
              'Joints task reference: sine (q_i0 + A sin(2 pi t / P)), quintic (start_rad -> goal_rad) or hold.',
              choices=('sine', 'quintic', 'hold'), read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.start_rad', 'double_array', [],
              'q_i0 / quintic start per joint of task.joint_subset (rad); empty = measured at arming.',
              -2 * math.pi, 2 * math.pi, read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.goal_rad', 'double_array', [],
              'Quintic goal per joint of task.joint_subset (rad); empty = the start.', -2 * math.pi, 2 * math.pi,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.amplitude_rad', 'double_array', [0.01],
              'Sine amplitude A (rad): one value, or one per joint of task.joint_subset.', -1.0, 1.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.period_s', 'double', 10.0, 'Sine period P (s).', 0.01, 3600.0,
              read_only_reason=_ARMING_FIXED),
    ParamSpec('reference.joints.duration_s', 'double', 4.0, 'Duration of the joints quintic (s).', 0.01, 3600.0,
              read_only_reason=_ARMING_FIXED),
)
SPECS: dict[str, ParamSpec] = {spec.name: spec for spec in PARAMETERS}
LIVE_PARAMETERS = tuple(spec.name for spec in PARAMETERS if not spec.read_only)


def coerced_parameters(values: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of the table, coerced to its type: the value in values, else the default (no range or
    cross-parameter check: ControllerConfig.from_parameters does those)."""
    return {spec.name: spec.coerce(values.get(spec.name, spec.default)) for spec in PARAMETERS}
