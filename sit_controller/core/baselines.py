"""Baseline controllers (core.controller.Controller, like SitController), for like-with-like comparisons.

All command torques beyond gravity (the robot compensates gravity itself, libfranka) through the same
InputLimiter as the SIT law (|u| <= tau_max, |du/dt| <= dtau_max). They track the same path as the
SIT law: the scenario's reference plus the law's TBG offset, with the law's horizons T_i,

    x_d(t) = x_r(t) + h1(t) e(0) + h2(t) e_dot(0)        (TbgBlendedReference)

which starts at the measured state at arming and is x_r from T on: the quintic by which the law's
filtered error eps = e - r makes e vanish, and how Franka's examples interpolate a goal instead of
stepping to it. In joint space pd and ctc track x_d; in task space (`task.space = task`) pd and ctc
track the joint path that realises x_d (second-order closed-loop IK, core.task_space.ReferenceIK,
from the measured state) and osc tracks x_d directly. Their telemetry `e = x - x_r`, `e_dot` is
always against the scenario's reference x_r, in its coordinates (joint angles, or the task stack),
as the SIT law's, so the metrics compare like with like.

Gravity: the robot's own compensation, as for the SIT law (none knows a payload). Friction (the
plant keeps the model file's joint frictionloss and damping) and unknown payloads: every baseline
has the integral action a user would add (no identified friction model is assumed),

    tau_I(k+1) = clip(tau_I(k) + dt K_I e_q(k), -tau_I_max, tau_I_max),  K_I = omega_I K_joint,

on its joint error e_q (the joint path error; osc: W (x_d - x)) with its own joint stiffness K_joint
(pd: k; ctc, osc: kp diag M(q) at arming), omega_I = 4 1/s (ctc: the loop s^3 + kd s^2 + kp s +
kp omega_I is stable for omega_I < kd), tau_I_max = 0.25 tau_max, and tau_I held on a tick whose
command was clipped or rate-limited (conditional integration: no windup). Plus the friction
feed-forward a user with the robot's identified friction would add, the model file's Coulomb
(frictionloss f_c) and viscous (damping d_v) terms at the desired joint rate dq_d:
    tau_F = f_c tanh(dq_d / 0.003 rad/s) + d_v dq_d.

    pd  (Franka's joint impedance example, with its Coriolis feed-forward):
        tau = k (q_d - q) + d (dq_d - dq) + C(q, dq) dq + tau_I,
        k = [600, 600, 600, 600, 250, 150, 50] Nm/rad, d = [30, 30, 30, 30, 10, 10, 5] Nm s/rad
    ctc (computed torque, nominal Pinocchio model of the one model file, armature included; no payload):
        tau = M(q) (ddq_d + kd (dq_d - dq) + kp (q_d - q)) + C(q, dq) dq + tau_I,  kp = 256 1/s^2, kd = 32 1/s
    osc (operational-space inverse dynamics on the same square task stack, same nominal model):
        tau = M(q) W (x_d_ddot + kd (x_d_dot - J dq) + kp (x_d - f(q)) - J_dot dq) + C(q, dq) dq + tau_I
        (= J^T Lambda (...) + C dq with Lambda = (J M^-1 J^T)^-1, since J is square), kp = 256, kd = 32
"""
from __future__ import annotations

from typing import cast

import numpy as np

from sit_controller.core.config import ControllerConfig
from sit_controller.core.controller import TrackingController, build_joint_reference
from sit_controller.core.generators import h1_h2
from sit_controller.core.law import horizons_per_component
from sit_controller.core.law_tick import FRICTION_SMOOTHING_RAD_S
from sit_controller.core.param_spec import ConfigError
from sit_controller.core.task_space import ReferenceIK, build_task_and_reference
from sit_controller.core.tasks import JointSpaceTask, TaskStack

FRANKA_IMPEDANCE_K_NM_RAD = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
FRANKA_IMPEDANCE_D_NM_S_RAD = (30.0, 30.0, 30.0, 30.0, 10.0, 10.0, 5.0)
INVERSE_DYNAMICS_KP_1_S2 = 256.0     # omega_n = 16 rad/s, critically damped
INVERSE_DYNAMICS_KD_1_S = 32.0
INTEGRAL_CORNER_1_S = 4.0            # omega_I: K_I = omega_I K_joint
INTEGRAL_TORQUE_FRACTION = 0.25      # tau_I_max = this * tau_max


class TbgBlendedReference:
    """x_d = x_r + h1 e(0) + h2 e_dot(0) (and its first two derivatives) with horizons T_i per
    component: the path the SIT law makes e follow, from the measured state to x_r by T_i."""

    def __init__(self, reference, horizon_s: np.ndarray):
        self.reference = reference
        self.horizon_s = np.array(horizon_s, dtype=float)
        n = self.horizon_s.size
        self.e0, self.e_dot0 = np.zeros(n), np.zeros(n)
        self.x, self.x_dot, self.x_ddot = np.zeros(n), np.zeros(n), np.zeros(n)

    def start(self, e0: np.ndarray, e_dot0: np.ndarray) -> None:
        """Latch e(0) = x(0) - x_r(0) and e_dot(0) at arming."""
        self.e0[:] = e0
        self.e_dot0[:] = e_dot0

    def evaluate(self, t_s: float) -> None:
        """Evaluate x_r at t_s and fill x, x_dot, x_ddot of x_d."""
        ref = self.reference
        ref.evaluate(t_s)
        h1, h1_dot, h1_ddot, h2, h2_dot, h2_ddot = h1_h2(t_s, self.horizon_s)
        self.x[:] = ref.x + h1 * self.e0 + h2 * self.e_dot0
        self.x_dot[:] = ref.x_dot + h1_dot * self.e0 + h2_dot * self.e_dot0
        self.x_ddot[:] = ref.x_ddot + h1_ddot * self.e0 + h2_ddot * self.e_dot0


class NominalDynamics:
    """M(q) a + C(q, dq) dq of the one model file by Pinocchio's RNEA with gravity removed (the
    robot adds gravity itself: nothing is compensated twice). The model knows no payload."""

    def __init__(self):
        import pinocchio

        from sit_controller.models import FR3_MJCF_PATH
        self._rnea, self._crba = pinocchio.rnea, pinocchio.crba
        self.model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
        self.model.gravity.linear[:] = 0.0
        self.data = self.model.createData()

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, out: np.ndarray) -> None:
        """out = M(q) ddq + C(q, dq) dq (Nm)."""
        out[:] = self._rnea(self.model, self.data, q, dq, ddq)

    def friction_torque(self, dq_desired: np.ndarray, out: np.ndarray) -> None:
        """out += f_c tanh(dq_d / FRICTION_SMOOTHING_RAD_S) + d dq_d: the model file's Coulomb
        (frictionloss) and viscous (damping) joint friction at the desired joint rate."""
        out += self.model.friction * np.tanh(dq_desired / FRICTION_SMOOTHING_RAD_S) + self.model.damping * dq_desired

    def mass_diagonal(self, q: np.ndarray) -> np.ndarray:
        """diag M(q) (kg m^2, armature included)."""
        return np.diag(self._crba(self.model, self.data, q)).copy()


class _Baseline(TrackingController):
    """The shared part: the scenario's task and reference, the blended path x_d to track (and its IK
    joint path), the integral action and the telemetry of the SitController interface (the limiter,
    arm / disarm / u: TrackingController). Subclasses fill `tau` (without tau_I) in `_torque` and give
    their joint stiffness."""

    tracks_task_directly = False

    def __init__(self, config: ControllerConfig):
        n = len(config.joint_names)
        if config.parameters['task.space'] == 'task':
            self.task, self.reference = build_task_and_reference(config)
        else:
            if self.tracks_task_directly:
                raise ConfigError('task.space', 'joint', 'task (this baseline works on a task stack)')
            self.task, self.reference = JointSpaceTask(n), build_joint_reference(config)
        super().__init__(config)
        self.desired = TbgBlendedReference(self.reference, horizons_per_component(config, self.task))
        self.tracked = self.desired           # evaluates x_r too
        use_ik = not (self.task.is_identity or self.tracks_task_directly)
        self.joint_reference = ReferenceIK(cast(TaskStack, self.task), self.desired) if use_ik else self.desired
        self.integral_gain_nm_rad_s = np.zeros(n)
        self.integral_max_nm = INTEGRAL_TORQUE_FRACTION * config.limits.tau_max_nm
        self.tau_integral = np.zeros(n)
        self._t_prev_s = 0.0
        self.e = np.zeros(n)
        self.e_dot = np.zeros(n)
        self.e_joint = np.zeros(n)
        self.dq_joint_desired = np.zeros(n)
        self.tau = np.zeros(n)
        self.dynamics = NominalDynamics()

    def _on_arm(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Start x_d at the measured state (and its IK joint path), reset the integrator."""
        self.reference.evaluate(0.0)
        self.desired.start(self.task.x - self.reference.x, self.task.x_dot - self.reference.x_dot)
        if isinstance(self.joint_reference, ReferenceIK):
            self.joint_reference.start(q)
        self.integral_gain_nm_rad_s[:] = INTEGRAL_CORNER_1_S * self._joint_stiffness_nm_rad(q)
        self.tau_integral[:] = 0.0
        self._t_prev_s = float(t_s)

    def step(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """One tick: task error telemetry, x_d, the baseline's torque plus tau_I, then the shared limits."""
        dt_s = max(t_s - self._t_prev_s, 0.0)
        self._t_prev_s = t_s
        t_rel = self._observe(t_s, q, dq)
        task, ref = self.task, self.reference
        np.subtract(task.x, ref.x, out=self.e)
        np.subtract(task.x_dot, ref.x_dot, out=self.e_dot)
        if isinstance(self.joint_reference, ReferenceIK):
            self.joint_reference.advance(t_rel)
        self._torque(q, dq)                   # fills tau and e_joint
        self.tau += self.tau_integral
        self.dynamics.friction_torque(self.dq_joint_desired, self.tau)
        u = self.limiter.apply(self.tau)
        if not (self.limiter.saturated_any or self.limiter.rate_limited_any):   # conditional integration
            self.tau_integral += dt_s * self.integral_gain_nm_rad_s * self.e_joint
            np.clip(self.tau_integral, -self.integral_max_nm, self.integral_max_nm, out=self.tau_integral)
        self.ticks += 1
        return u

    def _joint_stiffness_nm_rad(self, q: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _torque(self, q: np.ndarray, dq: np.ndarray) -> None:
        raise NotImplementedError


class JointImpedanceBaseline(_Baseline):
    """pd: Franka's joint impedance example, tau = k (q_d - q) + d (dq_d - dq) + C dq + tau_I (module docstring)."""

    def __init__(self, config: ControllerConfig, stiffness_nm_rad=FRANKA_IMPEDANCE_K_NM_RAD,
                 damping_nm_s_rad=FRANKA_IMPEDANCE_D_NM_S_RAD):
        super().__init__(config)
        self.stiffness_nm_rad = np.array(stiffness_nm_rad, dtype=float)
        self.damping_nm_s_rad = np.array(damping_nm_s_rad, dtype=float)
        self._zero = np.zeros_like(self.tau)
        self._coriolis = np.zeros_like(self.tau)

    def _joint_stiffness_nm_rad(self, q):
        return self.stiffness_nm_rad

    def _torque(self, q, dq):
        ref = self.joint_reference
        np.subtract(ref.x, q, out=self.e_joint)
        self.dq_joint_desired[:] = ref.x_dot
        self.dynamics.inverse_dynamics(q, dq, self._zero, self._coriolis)
        self.tau[:] = self.stiffness_nm_rad * self.e_joint + self.damping_nm_s_rad * (ref.x_dot - dq) + self._coriolis


class ComputedTorqueBaseline(_Baseline):
    """ctc: tau = M (ddq_d + kd (dq_d - dq) + kp (q_d - q)) + C dq + tau_I on the nominal model."""

    def __init__(self, config: ControllerConfig, kp_1_s2=INVERSE_DYNAMICS_KP_1_S2, kd_1_s=INVERSE_DYNAMICS_KD_1_S):
        super().__init__(config)
        self.kp_1_s2, self.kd_1_s = float(kp_1_s2), float(kd_1_s)
        self._ddq = np.zeros_like(self.tau)

    def _joint_stiffness_nm_rad(self, q):
        return self.kp_1_s2 * self.dynamics.mass_diagonal(q)

    def _torque(self, q, dq):
        ref, ddq = self.joint_reference, self._ddq
        np.subtract(ref.x, q, out=self.e_joint)
        self.dq_joint_desired[:] = ref.x_dot
        ddq[:] = ref.x_ddot + self.kd_1_s * (ref.x_dot - dq) + self.kp_1_s2 * self.e_joint
        self.dynamics.inverse_dynamics(q, dq, ddq, self.tau)


class OperationalSpaceBaseline(_Baseline):
    """osc: tau = M W (x_d_ddot + kd (x_d_dot - J dq) + kp (x_d - f(q)) - J_dot dq) + C dq + tau_I
    on the task stack (task space only)."""

    tracks_task_directly = True
    task: TaskStack           # task space only (__init__ refuses the joint space)

    def __init__(self, config: ControllerConfig, kp_1_s2=INVERSE_DYNAMICS_KP_1_S2, kd_1_s=INVERSE_DYNAMICS_KD_1_S):
        super().__init__(config)
        self.kp_1_s2, self.kd_1_s = float(kp_1_s2), float(kd_1_s)
        self._cmd = np.zeros_like(self.tau)
        self._ddq = np.zeros_like(self.tau)

    def _joint_stiffness_nm_rad(self, q):
        return self.kp_1_s2 * self.dynamics.mass_diagonal(q)

    def _torque(self, q, dq):
        task, desired, cmd = self.task, self.desired, self._cmd
        task.evaluate_drift(q, dq)
        np.subtract(desired.x, task.x, out=cmd)
        np.matmul(task.W, cmd, out=self.e_joint)          # the joint-space images of the task error
        np.matmul(task.W, desired.x_dot, out=self.dq_joint_desired)   # and of the desired task rate
        cmd *= self.kp_1_s2
        cmd += self.kd_1_s * (desired.x_dot - task.x_dot)
        cmd += desired.x_ddot
        cmd -= task.drift
        np.matmul(task.W, cmd, out=self._ddq)
        self.dynamics.inverse_dynamics(q, dq, self._ddq, self.tau)


BASELINES = {'pd': JointImpedanceBaseline, 'ctc': ComputedTorqueBaseline, 'osc': OperationalSpaceBaseline}
