"""MuJoCo plant that behaves like a Franka Research 3 under joint torque control (no ROS import).

What the real robot does with a torque command (libfranka, the Franka Control Interface documentation):
the command tau_d is the torque beyond gravity; the robot adds gravity compensation itself; |tau| <=
tau_max; the command is rate-limited against the last one by dtau_max * dt (franka::limitRate); the
first command is zero; non-finite commands are an error. The stack between a controller and the motors (the
JointGroupEffortController forwarder, controller_manager's cycle) applies a command one tick after the state it was
computed from at the earliest: command_delay_ticks n (default 1) delays every command by n ticks, command k acting
over tick k + n, zero over the first n ticks (nothing written yet). The plant reproduces that on the model of
sit_controller/models/fr3.xml, adds optional disturbances (a payload attached at the flange at a given
time, wrench pulses at the flange, a load hanging on a cable) and measurement noise, and is
deterministic: the same seed and commands give bitwise-identical trajectories.

Stepping is split as mj_step2 (apply the command, integrate) then mj_step1 (positions and
velocities of the new state), which is bitwise identical to mj_step; so between steps every
position-dependent quantity (flange pose, gravity-compensation torque) belongs to the state that
observe() reports.
"""

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from sim_bridge.model import (
    CABLE_SENSOR_NAME,
    PAYLOAD_BODY_NAME,
    PAYLOAD_RADIUS_M,
    arm_slices,
    build_model,
    place_load_below_flange,
)
from sim_bridge.robot_hold import RobotHold
from sit_controller.core.joint_vectors import all_finite
from sit_controller.core.saturation import InputLimiter
from sit_controller.models import DTAU_MAX_NM_S, FLANGE_SITE_NAME, HOME_Q, JOINT_NAMES, TAU_MAX_NM

COMMAND_DELAY_TICKS_RANGE = range(4)      # 0 (the command acts on the tick it answers) to 3 ticks
# The share of the model file's joint frictionloss the plant keeps by default: all of it, the plant of the
# offline experiments (docs/comparison.md). The bridge, as the robot's stack, defaults to the robot's 0
# (sim_bridge.params: its motor-friction compensation leaves an unknown residual; 0 is never kinder).
MODEL_FRICTION_RESIDUAL_FRACTION = 1.0


@dataclass(frozen=True)
class WrenchPulse:
    """A constant world-frame wrench at the flange while start_s <= t < start_s + duration_s."""
    start_s: float
    duration_s: float
    force_n: tuple = (0.0, 0.0, 0.0)
    torque_nm: tuple = (0.0, 0.0, 0.0)


class Fr3Plant:
    """Simulated FR3 taking libfranka-style torque commands, one MuJoCo step per command.

    step(tau_cmd_nm) clips to +-tau_max_nm, rate-limits against the last applied torque by
    dtau_max_nm_s * dt_s, and applies it as the motor ctrl; gravity compensation (when on) is
    MuJoCo's body gravcomp of link1..link7, like the robot's own. It never compensates the payload
    or the suspended load. The plant works on its own copy of `model`.

    friction_residual_fraction scales the model's arm joint frictionloss (the robot's motor-friction
    compensation tau_f leaves a residual; 1 = the model's friction, 0 = fully compensated).
    command_cutoff_hz (None: off) low-passes each command against the last applied torque before the
    clip, as libfranka's control() does (its default 100 Hz; with dtau_max_nm_s = inf, no rate limit,
    libfranka's default limit_rate = false).
    """

    def __init__(self, model=None, dt_s=0.001, gravity_compensation=True, tau_max_nm=TAU_MAX_NM,
                 dtau_max_nm_s=DTAU_MAX_NM_S, seed=0, q_noise_std_rad=0.0, dq_noise_std_rad_s=0.0,
                 payload_mass_kg=0.0, payload_attach_time_s=0.0, wrench_pulses=(), command_delay_ticks=1,
                 friction_residual_fraction=MODEL_FRICTION_RESIDUAL_FRACTION, command_cutoff_hz=None):
        self.model = copy.copy(model if model is not None else build_model())
        self.model.opt.timestep = dt_s
        self.data = mujoco.MjData(self.model)
        self.dt_s = dt_s
        qpos_slice, dof_slice, act_slice, arm_body_ids = arm_slices(self.model)
        n = len(JOINT_NAMES)
        tau_max_nm = np.asarray(tau_max_nm, dtype=float)
        if np.any(tau_max_nm > self.model.actuator_ctrlrange[act_slice, 1]):
            raise ValueError("tau_max_nm exceeds the model's actuator ctrlrange")
        # The robot's own clip and franka::limitRate window: the same limiter as the controller's.
        self._limiter = InputLimiter(tau_max_nm, dtau_max_nm_s, dt_s)
        self._limiter.apply(np.zeros(len(JOINT_NAMES)))   # load the compiled limiter now, not on step 1 (reset below)
        if not gravity_compensation:
            self.model.body_gravcomp[arm_body_ids] = 0.0
        # The robot's motor-friction compensation tau_f: what it leaves of the model's joint friction.
        self.friction_residual_fraction = float(friction_residual_fraction)
        self.model.dof_frictionloss[dof_slice] *= friction_residual_fraction
        # libfranka's control() low-pass on tau_d: y = g x + (1 - g) y_last, g = dt / (dt + 1 / (2 pi f_c))
        self._cutoff_gain = None if command_cutoff_hz is None else dt_s / (dt_s + 1.0 / (2 * np.pi * command_cutoff_hz))
        self._filtered_nm = np.zeros(n)
        self._seed = seed
        self._noise_std = np.array([[q_noise_std_rad], [dq_noise_std_rad_s]])  # rows: q, dq
        self._noisy = bool(np.any(self._noise_std > 0.0))

        self._set_up_loads(payload_mass_kg, payload_attach_time_s, wrench_pulses)

        # Persistent views into MjData and preallocated buffers: step() allocates no numpy arrays.
        self._qpos = self.data.qpos[qpos_slice]
        self._qvel = self.data.qvel[dof_slice]
        self._gravcomp_nm = self.data.qfrc_gravcomp[dof_slice]
        self._ctrl = self.data.ctrl[act_slice]
        self._wrench = self.data.xfrc_applied[self._payload_id]
        self._applied_nm = self._limiter.u
        if command_delay_ticks not in COMMAND_DELAY_TICKS_RANGE:
            raise ValueError(f"command_delay_ticks must be an integer in [0, {COMMAND_DELAY_TICKS_RANGE[-1]}], "
                             f"got {command_delay_ticks}")
        self.command_delay_ticks = int(command_delay_ticks)
        self._delay_line = np.zeros((self.command_delay_ticks, n))   # ring: row k % n holds command k - n
        self._state_obs = np.zeros((2, n))
        self._q_obs_rad, self._dq_obs_rad_s = self._state_obs
        self._noise = np.zeros((2, n))
        self._tau_obs_nm = np.zeros(n)
        self._hold = RobotHold(n)            # the robot's own stop while it holds the arm (set_holding)
        self.reset(HOME_Q)

    def _set_up_loads(self, payload_mass_kg, payload_attach_time_s, wrench_pulses):
        """The payload body (its idle mass and inertia, the attach tick), the wrench pulses as tick windows,
        the flange site and the cable sensor's address (None without a suspended load)."""
        dt_s = self.dt_s
        self._payload_id = self.model.body(PAYLOAD_BODY_NAME).id
        self._payload_idle_mass_kg = float(self.model.body_mass[self._payload_id])
        self._payload_idle_inertia = self.model.body_inertia[self._payload_id].copy()
        self._payload_mass_kg = payload_mass_kg
        self._payload_attach_tick = round(payload_attach_time_s / dt_s)
        # The payload body's centre of mass is the flange point, so its xfrc_applied row is a
        # wrench at the flange in the world frame.
        self._pulses = tuple((round(p.start_s / dt_s), round((p.start_s + p.duration_s) / dt_s),
                              np.concatenate([p.force_n, p.torque_nm]).astype(float))
                             for p in wrench_pulses)
        self._flange_id = self.model.site(FLANGE_SITE_NAME).id
        cable = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, CABLE_SENSOR_NAME)
        self._cable_adr = int(self.model.sensor_adr[cable]) if cable >= 0 else None

    def reset(self, q0_rad, dq0_rad_s=None):
        """Arm at q0_rad / dq0_rad_s (default 0), t = 0, last command zero, counters zero, noise
        generator re-seeded, payload attached only if its attach time is 0; a suspended load is
        put at rest below the flange (cable slack)."""
        mujoco.mj_resetData(self.model, self.data)
        self._qpos[:] = q0_rad
        self._qvel[:] = 0.0 if dq0_rad_s is None else dq0_rad_s
        if self._cable_adr is not None:
            mujoco.mj_kinematics(self.model, self.data)
            place_load_below_flange(self.model, self.data)
        self._set_payload(self._payload_mass_kg if self._payload_attach_tick <= 0 else 0.0)
        self._tick = 0
        self._hold.release()
        self._limiter.reset()
        self._delay_line.fill(0.0)
        self.clipped_ticks = 0
        self.rate_limited_ticks = 0
        self._rng = np.random.default_rng(self._seed)
        mujoco.mj_forward(self.model, self.data)

    def step(self, tau_cmd_nm):
        """Take one torque command (beyond gravity, like libfranka's tau_d) and step one tick with the
        command of command_delay_ticks ticks ago (this one when 0).

        Raises ValueError on a non-finite command or one not of length 7. Counts the ticks on which
        any joint was clipped to tau_max (clipped_ticks) or rate-limited (rate_limited_ticks).
        """
        command = np.asarray(tau_cmd_nm, dtype=float)
        if command.shape != (len(JOINT_NAMES),):
            raise ValueError(f"expected {len(JOINT_NAMES)} torques, got shape {command.shape}")
        if not all_finite(command):
            raise ValueError(f"non-finite torque command {command.tolist()}")
        if self._hold.active:                        # stopped: the robot's hold replaces the command
            applied_nm = self._hold.torque(self._qpos, self._qvel, self._limiter.tau_max_nm, self._applied_nm)
            self._delay_line.fill(0.0)                # what a stopped robot was sent never acts
        else:
            acting_nm = command
            if self.command_delay_ticks:
                slot = self._delay_line[self._tick % self.command_delay_ticks]
                acting_nm = slot                      # command tick - n (zero before the first n)
            if self._cutoff_gain is not None:
                acting_nm = _low_pass(acting_nm, self._applied_nm, self._cutoff_gain, self._filtered_nm)
            applied_nm = self._limiter.apply(acting_nm)
            if self.command_delay_ticks:
                np.copyto(slot, command)
            self.clipped_ticks += self._limiter.saturated_any
            self.rate_limited_ticks += self._limiter.rate_limited_any
        self._ctrl[:] = applied_nm
        self._wrench.fill(0.0)
        for start_tick, stop_tick, wrench in self._pulses:
            if start_tick <= self._tick < stop_tick:
                self._wrench += wrench
        mujoco.mj_step2(self.model, self.data)
        self._tick += 1
        if self._tick == self._payload_attach_tick:
            self._set_payload(self._payload_mass_kg)
        mujoco.mj_step1(self.model, self.data)

    @property
    def holding(self):
        """The robot is stopped and its joint controllers hold the stop posture (set_holding)."""
        return self._hold.active

    def set_holding(self, holding):
        """The robot's stop (True) or the start of torque control (False); no-op if already so.

        Stopped, every step applies the robot's hold (sim_bridge.robot_hold: a PD around the posture at the
        stop, tau = clip(K (q_s - q) - D dq, +-tau_max)) instead of the command, written as the applied
        torque (the limiter's last u). Released, torque control starts from zero: the next command is
        rate-limited against 0.
        """
        if holding == self.holding:
            return
        if not holding:
            self._hold.release()
            self._limiter.reset()
            return
        self._hold.start(self.model, self.data, self._qpos, self._qvel)

    def observe(self):
        """(t_s, q_rad, dq_rad_s, tau_measured_nm) of the current state.

        q and dq carry seeded Gaussian noise; tau_measured = applied motor torque + gravity
        compensation torque (what the joint torque sensors roughly see). The arrays are
        preallocated and overwritten on the next call: copy them to keep them.
        """
        np.copyto(self._q_obs_rad, self._qpos)
        np.copyto(self._dq_obs_rad_s, self._qvel)
        if self._noisy:
            self._rng.standard_normal(out=self._noise)
            self._noise *= self._noise_std
            self._state_obs += self._noise
        np.add(self._applied_nm, self._gravcomp_nm, out=self._tau_obs_nm)
        return self.time_s, self._q_obs_rad, self._dq_obs_rad_s, self._tau_obs_nm

    @property
    def time_s(self):
        """Simulated time: ticks since reset times dt_s."""
        return self._tick * self.dt_s

    @property
    def position_rad(self):
        """True joint positions (no measurement noise); a view, overwritten by step: copy to keep."""
        return self._qpos

    @property
    def velocity_rad_s(self):
        """True joint velocities (no measurement noise); a view, overwritten by step: copy to keep."""
        return self._qvel

    @property
    def last_applied_torque_nm(self):
        """Torque applied on the last tick, after clip and rate limit (overwritten by step)."""
        return self._applied_nm

    def flange_position_m(self):
        """Flange position in the world frame (copy)."""
        return self.data.site_xpos[self._flange_id].copy()

    def flange_rotation(self):
        """Flange rotation matrix, world from flange (copy)."""
        return self.data.site_xmat[self._flange_id].reshape(3, 3).copy()

    def cable_tension_n(self):
        """Cable force of the last tick (tendon limit force, 0 when slack); needs a model from
        build_model(suspended_load_mass_kg=...)."""
        if self._cable_adr is None:
            raise RuntimeError("the model has no suspended load")
        return float(self.data.sensordata[self._cable_adr])

    def _set_payload(self, mass_kg):
        """Payload body mass (an idle near-zero mass when mass_kg is 0) and sphere inertia."""
        if mass_kg > 0.0:
            self.model.body_mass[self._payload_id] = mass_kg
            self.model.body_inertia[self._payload_id] = 0.4 * mass_kg * PAYLOAD_RADIUS_M ** 2
        else:
            self.model.body_mass[self._payload_id] = self._payload_idle_mass_kg
            self.model.body_inertia[self._payload_id] = self._payload_idle_inertia


def _low_pass(command, last_nm, gain, out):
    """out = gain * command + (1 - gain) * last_nm (libfranka's lowpassFilter against the last torque)."""
    np.subtract(command, last_nm, out=out)
    out *= gain
    out += last_nm
    return out
