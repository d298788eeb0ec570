"""Task maps x = f(q) with Jacobian J = df/dq, and the torque direction W = J^-1.

A task object exposes `dim`, `task_sizes`, `is_identity`, and `evaluate(q, dq)` filling `x`,
`x_dot` (= J dq; the rows of `stacked` (2, dim)) and `W` (n x n, the (damped) inverse of the
stacked square Jacobian) in place.
JointSpaceTask is f = q; TaskStack stacks the task types of TASK_TYPES (joint subset, frame
position, z-axis-up posture) with Pinocchio kinematics of the one model file. A task type has
`prepare(jac)` (writes the constant part of its Jacobian rows, once), `fill(kin, q, x, jac)` and
`fill_drift(kin, dq, out)`.
"""
from __future__ import annotations

import itertools

import numpy as np

from sit_controller.core.jit import kernel


class JointSpaceTask:
    """f(q) = q, J = I, W = I: the joint-space special case (Remark 2 of the paper)."""

    def __init__(self, n_joints: int):
        self.dim = n_joints
        self.stacked = np.zeros((2, n_joints))     # rows x, x_dot
        self.x, self.x_dot = self.stacked
        self.W = np.eye(n_joints)
        self.is_identity = True
        self.damping = 0.0

    def evaluate(self, q: np.ndarray, dq: np.ndarray) -> None:
        """x = q, x_dot = dq (W stays I): joint_task_fill."""
        joint_task_fill(q, dq, self.stacked)


@kernel
def joint_task_fill(q, dq, stacked):
    """[x; x_dot] = [q; dq] in place: the joint-space task."""
    for i in range(q.size):
        stacked[0, i] = q[i]
        stacked[1, i] = dq[i]


# Component kinds of the task rows (one per row of x and J; `task_rows` computes them all)
JOINT, POSITION, POSTURE = 0, 1, 2


class _TaskRows:
    """A task type as component rows: `kinds` (JOINT, POSITION, POSTURE) and `args` (the joint
    index, the position axis, the posture column j) per row; `fill` is the compiled `task_rows`."""

    kinds: np.ndarray
    args: np.ndarray

    def prepare(self, jac: np.ndarray) -> None:
        """The constant Jacobian rows (e_i^T of a JOINT row), written once, by the stack."""
        for row, (kind, arg) in enumerate(zip(self.kinds, self.args, strict=True)):
            if kind == JOINT:
                jac[row] = 0.0
                jac[row, arg] = 1.0

    def fill(self, kin: FrameKinematics, q: np.ndarray, x: np.ndarray, jac: np.ndarray) -> None:
        """x and the q-dependent rows of J at the kinematics' last update(q)."""
        task_rows(self.kinds, self.args, q, kin.placement, kin.jacobian, x, jac)


class JointSubsetTask(_TaskRows):
    """f(q) = q_S for 0-based joint indices S: J has the unit rows e_i^T, drift J_dot dq = 0."""

    def __init__(self, joints: tuple[int, ...]):
        self.joints = np.array(joints, dtype=np.int64)
        self.size = self.joints.size
        self.name = 'joints'
        self.kinds, self.args = np.full(self.size, JOINT, dtype=np.int64), self.joints.copy()

    def fill_drift(self, kin: FrameKinematics, dq: np.ndarray, out: np.ndarray) -> None:
        """J_dot dq = 0: the rows are constant."""
        out[:] = 0.0


class FramePositionTask(_TaskRows):
    """f(q) = p (m), the frame origin in the world; J = the linear rows of the LOCAL_WORLD_ALIGNED
    frame Jacobian; J_dot dq = the frame's classical linear acceleration at ddq = 0."""

    size = 3
    name = 'position'
    kinds, args = np.full(3, POSITION, dtype=np.int64), np.arange(3, dtype=np.int64)

    def fill_drift(self, kin: FrameKinematics, dq: np.ndarray, out: np.ndarray) -> None:
        """J_dot dq = the frame's classical linear acceleration at ddq = 0 (update_bias)."""
        out[:] = kin.bias_linear


class ZAxisUpPostureTask(_TaskRows):
    """x = [r31, r32] (1): the world-z components of the frame's x and y axes, zero when the frame's
    z axis is vertical. With c_j = R e_j x e_z and omega = J_w dq (world frame):
        d/dt r3j = omega . c_j,  so J_j = c_j^T J_w,  and
        J_dot_j dq = alpha0 . c_j + omega . ((omega x R e_j) x e_z),  alpha0 = J_w_dot dq.
    """

    size = 2
    name = 'posture'
    kinds, args = np.full(2, POSTURE, dtype=np.int64), np.arange(2, dtype=np.int64)

    def fill_drift(self, kin: FrameKinematics, dq: np.ndarray, out: np.ndarray) -> None:
        """J_dot_j dq = alpha0 . c_j + omega . ((omega x R e_j) x e_z), for j = 1, 2 (class docstring)."""
        rot, omega, alpha0 = kin.rotation, kin.omega, kin.bias_angular
        for j in range(2):
            axis = rot[:, j]
            w_cross = np.cross(omega, axis)                 # d/dt (R e_j)
            out[j] = (alpha0[0] * axis[1] - alpha0[1] * axis[0]
                      + omega[0] * w_cross[1] - omega[1] * w_cross[0])


class FrameKinematics:
    """Pinocchio forward kinematics of one frame of the one model file (FR3_MJCF_PATH).

    `update(q)` sets `placement` (4 x 4 world from frame: `position` (m), `rotation`) and the 6 x n
    LOCAL_WORLD_ALIGNED `jacobian` (linear rows first), two Pinocchio calls; `update_bias(q, dq)`
    fills the frame's angular velocity `omega` and the classical acceleration at ddq = 0
    (`bias_linear`, `bias_angular`).
    """

    def __init__(self, frame: str, model=None):
        import pinocchio

        from sit_controller.models import FR3_MJCF_PATH
        self._pin = pinocchio
        self.model = model if model is not None else pinocchio.buildModelFromMJCF(str(FR3_MJCF_PATH))
        self.data = self.model.createData()
        if not self.model.existFrame(frame):
            raise KeyError(frame)
        self.frame = frame
        self.frame_id = self.model.getFrameId(frame)
        n = self.model.nv
        self.placement = np.eye(4)
        self.jacobian = np.zeros((6, n))
        self.omega = np.zeros(3)
        self.bias_linear = np.zeros(3)
        self.bias_angular = np.zeros(3)
        self._zero = np.zeros(n)

    def replica(self) -> FrameKinematics:
        """The same model and frame with its own Pinocchio data (for a second evaluation point)."""
        return FrameKinematics(self.frame, self.model)

    @property
    def position(self) -> np.ndarray:
        """The frame origin in the world (m), of the last update."""
        return self.placement[:3, 3]

    @property
    def rotation(self) -> np.ndarray:
        """The frame's rotation R (world from frame), of the last update."""
        return self.placement[:3, :3]

    def update(self, q: np.ndarray) -> None:
        """Frame Jacobian (LOCAL_WORLD_ALIGNED, linear rows first) and placement at q."""
        pin = self._pin
        self.jacobian = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        self.placement = pin.updateFramePlacement(self.model, self.data, self.frame_id).homogeneous

    def update_bias(self, q: np.ndarray, dq: np.ndarray) -> None:
        """omega and the classical acceleration at (q, dq, ddq = 0): bias_linear, bias_angular."""
        pin, model, data = self._pin, self.model, self.data
        pin.forwardKinematics(model, data, q, dq, self._zero)
        frame = pin.LOCAL_WORLD_ALIGNED
        self.omega[:] = pin.getFrameVelocity(model, data, self.frame_id, frame).angular
        bias = pin.getFrameClassicalAcceleration(model, data, self.frame_id, frame)
        self.bias_linear[:] = bias.linear
        self.bias_angular[:] = bias.angular


TASK_TYPES = {'position': FramePositionTask, 'posture': ZAxisUpPostureTask, 'joints': JointSubsetTask}


class TaskStack:
    """x = [f_1(q); ...; f_k(q)], J = [J_1; ...; J_k] square (sum m_i = n), W = damped J^-1.

    Damped least squares, W = J^T (J J^T + lambda^2 I)^-1, with the damping switched on only near a
    singularity: lambda^2 = lambda_max^2 (1 - (sigma_min / sigma_0)^2) when the smallest singular
    value sigma_min < sigma_0, else 0 (W = J^-1 exactly). `damping` (lambda) and `sigma_min` report it.
    `evaluate(q, dq)` fills x, x_dot = J dq, J and W in place; `evaluate_drift(q, dq)` fills
    `drift` = J_dot dq (for inverse-dynamics baselines and second-order IK).
    """

    is_identity = False

    def __init__(self, tasks, kinematics: FrameKinematics, damping_max: float = 0.05,
                 sigma_threshold: float = 0.05):
        self.tasks = tuple(tasks)
        self.kinematics = kinematics
        self.task_sizes = tuple(task.size for task in self.tasks)
        self.dim = sum(self.task_sizes)
        n = kinematics.model.nv
        if self.dim != n:
            raise ValueError(f'task dimensions {self.task_sizes} sum to {self.dim}, not {n}')
        bounds = np.cumsum((0,) + self.task_sizes)
        self.slices = {task.name: slice(int(a), int(b))
                       for task, (a, b) in zip(self.tasks, itertools.pairwise(bounds), strict=True)}
        self.damping_max, self.sigma_threshold = float(damping_max), float(sigma_threshold)
        self.stacked = np.zeros((2, n))       # rows x, x_dot
        self.x, self.x_dot = self.stacked
        self.J = np.zeros((n, n))
        self.W = np.zeros((n, n))
        self.drift = np.zeros(n)
        self.damping = 0.0
        self._sigma_min: float | None = 0.0
        self._jjt = np.zeros((n, n))
        self._views = [(task, self.x[s], self.J[s], self.drift[s])
                       for task, s in zip(self.tasks, self.slices.values(), strict=True)]
        for task, _, jac, _ in self._views:
            task.prepare(jac)
        self._kinds = np.concatenate([task.kinds for task in self.tasks])
        self._args = np.concatenate([task.args for task in self.tasks])

    def replica(self) -> TaskStack:
        """The same tasks and damping on their own kinematics data (evaluations do not interfere)."""
        return TaskStack(self.tasks, self.kinematics.replica(), self.damping_max, self.sigma_threshold)

    def evaluate(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill x, J, x_dot = J dq and W (the damped inverse)."""
        kin = self.kinematics
        kin.update(q)
        # one compiled call: the rows of every task, x_dot, and W = J^-1 when no damping is due
        if stack_rows_and_inverse(self._kinds, self._args, q, dq, kin.placement, kin.jacobian,
                                  self.sigma_threshold, self.x, self.J, self.x_dot, self.W):
            self._sigma_min = None                  # computed on demand (property sigma_min)
            self.damping = 0.0
            return
        self._sigma_min = float(np.linalg.svd(self.J, compute_uv=False)[-1])
        ratio = self._sigma_min / self.sigma_threshold
        damping_sq = self.damping_max**2 * (1.0 - ratio**2) if ratio < 1.0 else 0.0
        self.damping = damping_sq**0.5
        np.matmul(self.J, self.J.T, out=self._jjt)
        self._jjt.flat[::self.dim + 1] += damping_sq
        self.W[:] = np.linalg.solve(self._jjt, self.J).T

    @property
    def sigma_min(self) -> float:
        """Smallest singular value of J at the last evaluate (an SVD only when asked, if it was skipped)."""
        if self._sigma_min is None:
            self._sigma_min = float(np.linalg.svd(self.J, compute_uv=False)[-1])
        return self._sigma_min

    def evaluate_drift(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill drift = J_dot(q, dq) dq (call after evaluate(q, dq))."""
        kin = self.kinematics
        kin.update_bias(q, dq)
        for task, _, _, drift in self._views:
            task.fill_drift(kin, dq, drift)



@kernel
def task_rows(kinds, args, q, placement, frame_jacobian, x, jac):
    """Row k of x and J by its kind (R = placement[:3, :3], J_w = frame_jacobian[3:]):
        JOINT i:      x_k = q_i                 (J row constant: e_i^T)
        POSITION a:   x_k = p_a,                J_k = frame_jacobian[a]
        POSTURE j:    x_k = r3j = R[2, j],      J_k = c_j^T J_w,  c_j = R e_j x e_z = (R[1, j], -R[0, j], 0)
    """
    for k in range(kinds.size):
        kind, a = kinds[k], args[k]
        if kind == JOINT:
            x[k] = q[a]
        elif kind == POSITION:
            x[k] = placement[a, 3]
            jac[k, :] = frame_jacobian[a, :]
        else:
            x[k] = placement[2, a]
            for i in range(jac.shape[1]):
                jac[k, i] = placement[1, a] * frame_jacobian[3, i] - placement[0, a] * frame_jacobian[4, i]


@kernel
def stack_rows_and_inverse(kinds, args, q, dq, placement, frame_jacobian, sigma_threshold, x, J, x_dot, W):
    """task_rows of the whole stack, x_dot = J dq; then, since sigma_min = 1 / |J^-1|_2 >= 1 / |J^-1|_F:
    if 1 / |J^-1|_F >= sigma_threshold no damping is due, W = J^-1 and True; else False (W untouched,
    also for a singular J) and the caller damps."""
    task_rows(kinds, args, q, placement, frame_jacobian, x, J)
    n = dq.size
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += J[i, k] * dq[k]
        x_dot[i] = acc
    try:
        inverse = np.linalg.inv(J)
    except Exception:  # noqa: BLE001  singular to machine precision (numba catches only Exception)
        return False
    inverse_sq = 0.0
    for i in range(n):
        for k in range(n):
            inverse_sq += inverse[i, k] * inverse[i, k]
    if not 1.0 / np.sqrt(inverse_sq) >= sigma_threshold:      # NaN: not exact either
        return False
    W[:] = inverse
    return True
