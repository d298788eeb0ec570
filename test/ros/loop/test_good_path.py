"""ros.loop.good_path: the usual tick in one compiled call gives what the two-step path (RawStateJudge,
then SitController.step) gives, bit for bit, on a closed loop of the MuJoCo FR3 with bad, late and
re-ordered states among the good ones: the same commands, telemetry, held state and judgement; and
it does take the usual ticks."""
import math

import numpy as np
import pytest

pytest.importorskip('rclpy')
from rclpy.serialization import serialize_message

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.params_file import read_node_parameters
from sit_controller.experiment.runner import build_plant
from sit_controller.experiment.scenario import load_scenario
from sit_controller.models import HOME_Q, Q_MAX_TIGHT_RAD
from sit_controller.paths import config_dir
from sit_controller.ros.decisions.arming import ArmingTracker
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.decisions.state_verdicts import Action
from sit_controller.ros.decisions.supervisor import Operation, Supervisor
from sit_controller.ros.loop import cdr, telemetry
from sit_controller.ros.loop.good_path import GoodPath
from sit_controller.ros.loop.raw_state import RawStateJudge

from ros_helpers import joint_state

NAMES = [f'fr3_joint{i}' for i in range(1, 8)]
ORDER = [3, 1, 0, 2, 6, 5, 4]
TICKS = 1500
# tick -> what is sent instead of the plant's state at that tick (the good state follows it)
EVENTS = {300: 'nan', 400: 'same_stamp', 500: 'old_stamp', 600: 'permuted', 601: 'permuted', 800: 'gap'}


class Side:
    """One controller as the node drives it: the good path if given, else judge + step."""

    def __init__(self, config: ControllerConfig, good: bool):
        lim = config.limits
        self.state_input = StateInput(NAMES, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s, max_gap_s=0.1)
        self.controller = SitController(config, measured=self.state_input.held)
        self.judge = RawStateJudge()
        self.command = cdr.Float64ArrayEncoder(7)
        self.good = GoodPath(self.judge, self.state_input, self.controller, self.command.data) if good else None
        self.rows = []

    def receive(self, raw: bytes) -> bytes | None:
        """The command bytes this state is answered with (None: ignored, the last command held)."""
        controller, state_input = self.controller, self.state_input
        if self.good is not None and controller.armed and self.good.tick(raw):
            controller.record_outputs(self.good.outputs)
        else:
            verdict = self.judge.judge(raw, state_input)
            if verdict.action == Action.IGNORE:
                return None
            assert verdict.action in (Action.STEP, Action.RESTART), verdict
            if verdict.action == Action.RESTART or not controller.armed:
                controller.arm(state_input.t_s, state_input.q, state_input.dq)
            np.copyto(self.command.data, controller.tick(state_input.t_s))
        self.rows.append(telemetry.pack(controller, state_input.t_s, state_input.q, state_input.dq,
                                        np.zeros(telemetry.SIZE)).tobytes() + state_input.held.tobytes())
        return self.command.to_bytes()


def test_the_good_path_answers_as_the_two_step_path_bit_for_bit():
    scenario = load_scenario(config_dir() / 'experiments' / 'joint_space.yaml')
    config = ControllerConfig.from_parameters(read_node_parameters(config_dir() / 'controller_joint_space.yaml'))
    plant = build_plant(scenario)
    good, two_step = Side(config, good=True), Side(config, good=False)
    encoder, permuted = cdr.JointStateEncoder(NAMES), cdr.JointStateEncoder([NAMES[i] for i in ORDER])
    offset_ns = 1_000                       # the driver's clock ahead of the plant's; 0.2 s more after the gap
    for k in range(TICKS):
        t_s, q, dq, tau = plant.observe()
        event = EVENTS.get(k, 'good')
        offset_ns += 200_000_000 if event == 'gap' else 0      # states lost: a stale gap (RESTART), re-armed
        stamp_ns = round(t_s * 1e9) + offset_ns
        states = {'nan': [(stamp_ns - 1, np.where(np.arange(7) == 2, math.nan, q), dq), (stamp_ns, q, dq)],
                  'same_stamp': [(stamp_ns - 1_000_000, q, dq), (stamp_ns, q, dq)],
                  'old_stamp': [(stamp_ns - 3_000_000, q, dq), (stamp_ns, q, dq)]}.get(event, [(stamp_ns, q, dq)])
        answers = []
        for stamp, q_sent, dq_sent in states:
            sender, index = (permuted, ORDER) if event == 'permuted' else (encoder, slice(None))
            sender.position[:], sender.velocity[:], sender.effort[:] = q_sent[index], dq_sent[index], tau[index]
            sender.set_stamp(*divmod(stamp, 1_000_000_000))
            raw = sender.to_bytes()
            answers = [side.receive(raw) for side in (good, two_step)]
            assert [a if a is None else cdr.float64_array_data(a).tobytes() for a in answers] == \
                [a if a is None else cdr.float64_array_data(a).tobytes() for a in answers[::-1]], (k, event)
        plant.step(cdr.float64_array_data(answers[0]))
    assert good.rows == two_step.rows
    assert np.abs(good.controller.u).max() > 0.5                     # the law was really commanding
    assert good.good.ticks > 0.95 * TICKS and good.controller.ticks == two_step.controller.ticks


class _Quiet:
    """A logger that drops every line (the supervisor's)."""

    def warning(self, line):
        pass

    def error(self, line):
        pass


class Route:
    """One node's routing of a state as ControllerNode._on_state and _carry_out do it, without ROS: the
    good path first (when given, and the supervisor steps every state), the two-step path otherwise;
    `receive` returns what the state changed (commands sent, verdict record, held state, law state)."""

    def __init__(self, config: ControllerConfig, good: bool):
        lim = config.limits
        self.state_input = StateInput(NAMES, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s, max_gap_s=0.05)
        self.controller = SitController(config, measured=self.state_input.held)
        self.arming, self.judge = ArmingTracker(self.controller), RawStateJudge()
        self.supervisor = Supervisor(1.0, _Quiet(), step_on_state=True)
        self.command = cdr.Float64ArrayEncoder(7)
        self.good = GoodPath(self.judge, self.state_input, self.controller, self.command.data) if good else None
        self.sent: list[bytes] = []

    def receive(self, raw: bytes, rx_ns: int) -> tuple:
        state_input, supervisor = self.state_input, self.supervisor
        self.sent = []
        if self.good is not None and supervisor.steps_every_state and self.good.tick(raw):
            self.carry_out(supervisor.state(Action.STEP, None, '', rx_ns), stepped=True)
        else:
            try:
                verdict = self.judge.judge(raw, state_input)
            except cdr.CdrError as err:
                self.carry_out(supervisor.state(Action.IGNORE, 'malformed', str(err), 0))
            else:
                self.carry_out(supervisor.state(verdict.action, verdict.reason, state_input.detail, rx_ns))
        if supervisor.mode == 'faulted':                  # ~/rearm at once, its START answered
            operations, refused = supervisor.rearm(rx_ns, state_input.clear_fault)
            self.carry_out(operations if refused else (*operations, *supervisor.started()))
        return (self.sent, str(supervisor.mode), dict(supervisor.faults), state_input.record.tobytes(),
                state_input.held.tobytes(), state_input.detail, self.controller.state.tobytes(),
                self.controller.armed, self.controller.ticks, self.controller.breach_ticks)

    def carry_out(self, operations, stepped: bool = False) -> None:
        state_input, controller = self.state_input, self.controller
        for op in operations:
            if op == Operation.STEP and stepped:
                controller.record_outputs(self.good.outputs)
                self.sent.append(self.command.to_bytes())
            elif op == Operation.STEP:
                np.copyto(self.command.data, controller.tick(state_input.t_s))
                self.sent.append(self.command.to_bytes())
            elif op == Operation.ARM:
                self.arming.arm(state_input.t_s, state_input.q, state_input.dq)
                self.supervisor.arm_done(state_input.t_s)
            elif op in (Operation.DISARM, Operation.ZERO):
                if op == Operation.DISARM:
                    self.arming.disarm()
                self.sent.append(b'zero')
            elif op == Operation.FORGET:
                state_input.forget_time()
            elif op == Operation.START:
                self.carry_out(self.supervisor.started())


# what a state of the sequence is made of: its kind -> (stamp step in ns after the last state, how it is changed)
KINDS = ('good', 'same_stamp', 'backwards', 'gap', 'nan_position', 'nan_velocity', 'inf_velocity', 'short_position',
         'no_velocity', 'long_velocity', 'permuted', 'unknown_name', 'outside_limits', 'malformed')
WEIGHTS = np.array([60, 4, 4, 2, 3, 3, 2, 2, 2, 2, 4, 4, 1, 1], float)


def state_sequence(count: int, seed: int):
    """count serialized JointStates around HOME_Q, 1 ms apart, mostly good ones, among them every other
    KIND: stamps repeated, backwards or past the stale gap, NaN and inf values, wrong lengths, other
    name orders, an unknown name, a state outside the limits, bytes that are no JointState."""
    rng = np.random.default_rng(seed)
    stamp_ns = 5_000_000_000
    for k in range(count):
        kind = KINDS[rng.choice(len(KINDS), p=WEIGHTS / WEIGHTS.sum())] if k > 20 else 'good'
        stamp_ns += {'same_stamp': 0, 'backwards': -2_000_000, 'gap': 80_000_000}.get(kind, 1_000_000)
        q = HOME_Q + 0.05 * np.sin(1e-3 * k + np.arange(7))
        dq = 0.05 * np.cos(1e-3 * k + np.arange(7))
        names = list(NAMES)
        if kind == 'nan_position':
            q[rng.integers(7)] = math.nan
        elif kind in ('nan_velocity', 'inf_velocity'):
            dq[rng.integers(7)] = math.nan if kind == 'nan_velocity' else math.inf
        elif kind == 'outside_limits':
            q[3] = Q_MAX_TIGHT_RAD[3] + 0.2
        positions, velocities = list(q), list(dq)
        if kind == 'short_position':
            positions = positions[:6]
        elif kind == 'no_velocity':
            velocities = []
        elif kind == 'long_velocity':
            velocities = [*velocities, 0.0]
        elif kind == 'permuted':
            names, positions, velocities = ([v[i] for i in ORDER] for v in (names, positions, velocities))
        elif kind == 'unknown_name':
            names, positions, velocities = [*names, 'gripper'], [*positions, 0.01], [*velocities, 0.0]
        raw = serialize_message(joint_state(stamp_ns * 1e-9, positions, velocities, names))
        yield kind, (raw[:-5] if kind == 'malformed' else raw), stamp_ns


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_every_state_is_routed_alike_with_the_good_path_or_without_it(seed):
    """The same states through the node's routing with the good path and without it: every state ends
    with the same commands, verdict record (last stamp, gap, unknown names), held state, detail,
    supervisor mode and faults, and law state, bit for bit. A second copy of the stamp rule or of the
    state copy that differed in any case here would part them."""
    config = ControllerConfig.from_parameters(read_node_parameters(config_dir() / 'controller_joint_space.yaml'))
    fast, two_step = Route(config, good=True), Route(config, good=False)
    seen = set()
    for kind, raw, stamp_ns in state_sequence(3000, seed):
        outcomes = [route.receive(raw, stamp_ns) for route in (fast, two_step)]
        assert outcomes[0] == outcomes[1], (kind, stamp_ns)
        seen.add(kind)
    assert seen == set(KINDS)
    assert fast.good.ticks > 1000 and fast.controller.ticks == two_step.controller.ticks
    assert np.abs(fast.controller.u).max() > 0.0                      # the law was commanding
