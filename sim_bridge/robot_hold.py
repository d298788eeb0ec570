"""The robot's own stop (franka_hardware stopRobot, libfranka Robot::stop; docs/safety.md): its joint
controllers hold the posture (no ROS import). Modelled as a joint-space PD around the stop posture q_s:

    tau = clip(K (q_s - q) - D dq, +-tau_max),   D_i = 2 HOLD_DAMPING_RATIO sqrt(K_i M_ii(q_s))

K = HOLD_STIFFNESS_NM_RAD (that of libfranka's examples' setJointImpedance), damped critically on the
inertia at the stop posture. A joint faster than HOLD_REST_RAD_S at the stop is braked first (q_s_i
follows q_i: the damping alone) and held where it came below that speed, as the robot brakes to a stop
without swinging back. sim_bridge.plant applies it instead of the command while the robot is stopped.
"""
import mujoco
import numpy as np

from sim_bridge.model import arm_slices

HOLD_STIFFNESS_NM_RAD = (3000.0, 3000.0, 3000.0, 2500.0, 2500.0, 2000.0, 2000.0)
HOLD_DAMPING_RATIO = 1.0
# a joint faster than this at the stop is braked (the damping alone) until it is slower, then held there
HOLD_REST_RAD_S = 0.05


class RobotHold:
    """The hold of one arm of n joints; `q_rad` is the stop posture while active (None otherwise)."""

    def __init__(self, n: int):
        self.q_rad = None
        self._stiffness_nm_rad = np.array(HOLD_STIFFNESS_NM_RAD)
        self._damping_nms_rad = np.zeros(n)
        self._torque_nm = np.zeros(n)
        self._braking = np.zeros(n, bool)   # joints still braking towards rest

    @property
    def active(self) -> bool:
        """The robot is stopped and holds its stop posture."""
        return self.q_rad is not None

    def start(self, model, data, position_rad, velocity_rad_s) -> None:
        """Stop at the present state: D from the mass matrix at q_s = position_rad (module docstring), the
        joints faster than HOLD_REST_RAD_S braking."""
        dofs = arm_slices(model)[1]
        mass_matrix = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, mass_matrix)
        self._damping_nms_rad[:] = 2.0 * HOLD_DAMPING_RATIO * np.sqrt(
            self._stiffness_nm_rad * mass_matrix.diagonal()[dofs])
        self.q_rad = position_rad.copy()
        np.greater(np.abs(velocity_rad_s), HOLD_REST_RAD_S, out=self._braking)

    def release(self) -> None:
        """Torque control starts again: no posture held."""
        self.q_rad = None

    def torque(self, position_rad, velocity_rad_s, tau_max_nm, out):
        """The holding torque of this tick (module docstring) written into out; a joint below
        HOLD_REST_RAD_S once is held from then on."""
        hold, braking = self._torque_nm, self._braking
        if braking.any():
            braking &= np.abs(velocity_rad_s) > HOLD_REST_RAD_S
            np.copyto(self.q_rad, position_rad, where=braking)
        np.subtract(self.q_rad, position_rad, out=hold)
        hold *= self._stiffness_nm_rad
        np.multiply(self._damping_nms_rad, velocity_rad_s, out=out)
        hold -= out
        np.clip(hold, -tau_max_nm, tau_max_nm, out=out)
        return out
