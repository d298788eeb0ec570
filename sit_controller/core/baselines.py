"""Baseline controllers (core.controller.Controller, like SitController), for like-with-like comparisons.

All command torques beyond gravity (the robot compensates gravity itself, FR3.md) through the same
InputLimiter as the SIT law (|u| <= tau_max, |du/dt| <= dtau_max). They track the same reference:
  - joint space: the `reference.*` joint quintic;
  - task space (`task.space = task`): pd and ctc track the joint path that realises the task
    reference exactly (second-order closed-loop IK of it, core.task_space.ReferenceIK, started at
    arming from the measured state); osc tracks the task reference directly.
Their telemetry `e = x - x_r`, `e_dot` is always in the coordinates of the scenario's task (joint
angles, or the task stack), so the metrics compare like with like.

    pd  (Franka's joint impedance example):  tau = k (q_r - q) + d (dq_r - dq),
        k = [600, 600, 600, 600, 250, 150, 50] Nm/rad, d = [30, 30, 30, 30, 10, 10, 5] Nm s/rad
    ctc (computed torque, nominal Pinocchio model of the one model file; no payload, no friction):
        tau = M(q) (ddq_r + kd (dq_r - dq) + kp (q_r - q)) + C(q, dq) dq,   kp = 256 1/s^2, kd = 32 1/s
    osc (operational-space inverse dynamics on the same square task stack, same nominal model):
        tau = M(q) W (x_r_ddot + kd (x_r_dot - J dq) + kp (x_r - f(q)) - J_dot dq) + C(q, dq) dq
        (= J^T Lambda (...) + C dq with Lambda = (J M^-1 J^T)^-1, since J is square), kp = 256, kd = 32
"""
from __future__ import annotations

import numpy as np

from sit_controller.core.config import ConfigError, ControllerConfig
from sit_controller.core.controller import TrackingController, build_joint_reference
from sit_controller.core.task_space import ReferenceIK, build_task_and_reference
from sit_controller.core.tasks import JointSpaceTask

FRANKA_IMPEDANCE_K_NM_RAD = (600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0)
FRANKA_IMPEDANCE_D_NM_S_RAD = (30.0, 30.0, 30.0, 30.0, 10.0, 10.0, 5.0)
INVERSE_DYNAMICS_KP_1_S2 = 256.0     # omega_n = 16 rad/s, critically damped
INVERSE_DYNAMICS_KD_1_S = 32.0


class NominalDynamics:
    """M(q) a + C(q, dq) dq of the one model file by Pinocchio's RNEA with gravity removed (the
    robot adds gravity itself: nothing is compensated twice). The model knows no payload."""

    def __init__(self):
        import pinocchio

        from sit_controller.models import FR3_MJCF_PATH
        self._rnea = pinocchio.rnea
        self.model = pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
        self.model.gravity.linear[:] = 0.0
        self.data = self.model.createData()

    def inverse_dynamics(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, out: np.ndarray) -> None:
        """out = M(q) ddq + C(q, dq) dq (Nm)."""
        out[:] = self._rnea(self.model, self.data, q, dq, ddq)


class _Baseline(TrackingController):
    """The shared part of the baselines: the joint reference to track (the scenario's, or the IK path
    of its task reference) and the SitController telemetry e, e_dot, tau. Subclasses fill `tau` in
    `_torque`."""

    tracks_task_directly = False

    def __init__(self, config: ControllerConfig):
        n = len(config.joint_names)
        if config.parameters['task.space'] == 'task':
            self.task, self.reference = build_task_and_reference(config)
            self.joint_reference = None if self.tracks_task_directly else ReferenceIK(self.task, self.reference)
        else:
            if self.tracks_task_directly:
                raise ConfigError('task.space', 'joint', 'task (this baseline works on a task stack)')
            self.task, self.reference = JointSpaceTask(n), build_joint_reference(config)
            self.joint_reference = self.reference
        super().__init__(config)
        self.e = np.zeros(n)
        self.e_dot = np.zeros(n)
        self.tau = np.zeros(n)

    def _on_arm(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Start the IK joint path of a task reference at the measured state."""
        if not self.task.is_identity and self.joint_reference is not None:
            self.joint_reference.start(q)

    def step(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """One tick: task error telemetry, the baseline's torque, then the shared limits."""
        t_rel = self._observe(t_s, q, dq)
        np.subtract(self.task.x, self.reference.x, out=self.e)
        np.subtract(self.task.x_dot, self.reference.x_dot, out=self.e_dot)
        if self.joint_reference is not None and self.joint_reference is not self.reference:
            self.joint_reference.advance(t_rel)
        self._torque(q, dq)
        self.ticks += 1
        return self.limiter.apply(self.tau)

    def _torque(self, q: np.ndarray, dq: np.ndarray) -> None:
        raise NotImplementedError


class JointImpedanceBaseline(_Baseline):
    """pd: Franka's joint impedance example, tau = k (q_r - q) + d (dq_r - dq) (module docstring)."""

    def __init__(self, config: ControllerConfig, stiffness_nm_rad=FRANKA_IMPEDANCE_K_NM_RAD,
                 damping_nm_s_rad=FRANKA_IMPEDANCE_D_NM_S_RAD):
        super().__init__(config)
        self.stiffness_nm_rad = np.array(stiffness_nm_rad, dtype=float)
        self.damping_nm_s_rad = np.array(damping_nm_s_rad, dtype=float)
        self._tmp = np.zeros_like(self.tau)

    def _torque(self, q, dq):
        ref = self.joint_reference
        np.subtract(ref.x, q, out=self.tau)
        self.tau *= self.stiffness_nm_rad
        np.subtract(ref.x_dot, dq, out=self._tmp)
        self._tmp *= self.damping_nm_s_rad
        self.tau += self._tmp


class ComputedTorqueBaseline(_Baseline):
    """ctc: tau = M (ddq_r + kd (dq_r - dq) + kp (q_r - q)) + C dq on the nominal model."""

    def __init__(self, config: ControllerConfig, kp_1_s2=INVERSE_DYNAMICS_KP_1_S2, kd_1_s=INVERSE_DYNAMICS_KD_1_S):
        super().__init__(config)
        self.kp_1_s2, self.kd_1_s = float(kp_1_s2), float(kd_1_s)
        self.dynamics = NominalDynamics()
        self._ddq = np.zeros_like(self.tau)

    def _torque(self, q, dq):
        ref, ddq = self.joint_reference, self._ddq
        np.subtract(ref.x, q, out=ddq)
        ddq *= self.kp_1_s2
        ddq += self.kd_1_s * (ref.x_dot - dq)
        ddq += ref.x_ddot
        self.dynamics.inverse_dynamics(q, dq, ddq, self.tau)


class OperationalSpaceBaseline(_Baseline):
    """osc: tau = M W (x_r_ddot + kd e_dot_r + kp e_r - J_dot dq) + C dq on the task stack (task space only)."""

    tracks_task_directly = True

    def __init__(self, config: ControllerConfig, kp_1_s2=INVERSE_DYNAMICS_KP_1_S2, kd_1_s=INVERSE_DYNAMICS_KD_1_S):
        super().__init__(config)
        self.kp_1_s2, self.kd_1_s = float(kp_1_s2), float(kd_1_s)
        self.dynamics = NominalDynamics()
        self._cmd = np.zeros_like(self.tau)
        self._ddq = np.zeros_like(self.tau)

    def _torque(self, q, dq):
        task, cmd = self.task, self._cmd
        task.evaluate_drift(q, dq)
        np.multiply(self.e, -self.kp_1_s2, out=cmd)
        cmd -= self.kd_1_s * self.e_dot
        cmd += self.reference.x_ddot
        cmd -= task.drift
        np.matmul(task.W, cmd, out=self._ddq)
        self.dynamics.inverse_dynamics(q, dq, self._ddq, self.tau)


BASELINES = {'pd': JointImpedanceBaseline, 'ctc': ComputedTorqueBaseline, 'osc': OperationalSpaceBaseline}
