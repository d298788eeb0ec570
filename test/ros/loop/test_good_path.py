"""ros.loop.good_path: the usual tick in one compiled call gives what the two-step path (RawStateJudge,
then SitController.step) gives, bit for bit, on a closed loop of the MuJoCo FR3 with bad, late and
re-ordered states among the good ones: the same commands, telemetry, held state and judgement; and
it does take the usual ticks."""
import math

import numpy as np
import pytest

pytest.importorskip('rclpy')
from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.params_file import read_node_parameters
from sit_controller.experiment.runner import build_plant
from sit_controller.experiment.scenario import load_scenario
from sit_controller.paths import config_dir
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.decisions.state_verdicts import Action
from sit_controller.ros.loop import cdr, telemetry
from sit_controller.ros.loop.good_path import GoodPath
from sit_controller.ros.loop.raw_state import RawStateJudge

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
