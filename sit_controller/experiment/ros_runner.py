"""sit-experiment --transport ros: the scenario through the two ROS nodes, in lockstep.

The bridge (sim_bridge) and the controller (sit_controller) run as two separate processes, each
with a parameter file generated from the scenario, in their own ROS_DOMAIN_ID with localhost-only
discovery. This process subscribes to the controller's `~/telemetry` (reliable, deep queue) and
builds the same Recording as the in-process runner. Lockstep with the arming state = the first
state at t = 0 and the order observe -> step -> plant.step makes it the same computation as the
in-process run (noise off: same numbers up to float rounding of the stamps).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import yaml

from sim_bridge.params import BRIDGE_PARAMETERS
from sim_bridge.plant import MODEL_FRICTION_RESIDUAL_FRACTION
from sit_controller import cell, processes
from sit_controller.contract.topics import TELEMETRY_TOPIC as OWN_TELEMETRY_TOPIC
from sit_controller.contract.topics import own_topic
from sit_controller.core.params_file import CONTROLLER_NODE_NAME
from sit_controller.experiment.metrics import disturbance_end_s
from sit_controller.experiment.recording import Recording, recording_for
from sit_controller.experiment.scenario import Scenario
from sit_controller.ros.loop import cdr, rt, telemetry
from sit_controller.ros.parameters.declaration import ros_parameters_document

BRIDGE_NODE_NAME = cell.BRIDGE
BRIDGE_DEFAULTS = {spec.name: spec.default for spec in BRIDGE_PARAMETERS}
TELEMETRY_TOPIC = own_topic(CONTROLLER_NODE_NAME, OWN_TELEMETRY_TOPIC)
PLANT_DT_S = 0.001


class RosTransportError(RuntimeError):
    """The ROS run could not start or did not deliver a complete, contiguous run."""


def controller_parameters(scenario: Scenario) -> dict:
    """The controller's parameter file: the scenario's full validated set + use_sim_time."""
    flat = dict(scenario.controller_config().parameters)
    flat['use_sim_time'] = True
    return ros_parameters_document(CONTROLLER_NODE_NAME, flat)


def bridge_parameters(scenario: Scenario, results_path: Path | None = None) -> dict:
    """The bridge's parameter file: scenario.plant + initial state + seed, lockstep, duration
    (+ results_path: the bridge's loop statistics as JSON, for sit-bench)."""
    plant = dict(scenario.plant)
    flat = {'mode': 'lockstep', 'duration_s': float(scenario.duration_s),
            'results_path': str(results_path) if results_path else '',
            'initial_q_rad': [float(v) for v in scenario.initial_q_rad], 'seed': int(scenario.seed),
            'clock_every_ticks': 10,    # the controller's stale check needs no 1 kHz /clock (docs/realtime.md)
            # the in-process plant's friction unless the scenario sets it (the bridge's own default is the robot's)
            'friction_residual_fraction': MODEL_FRICTION_RESIDUAL_FRACTION}
    for key, value in plant.items():
        if key == 'wrench_pulses':
            pulses = value or []
            flat['wrench_pulses.start_s'] = [float(p['start_s']) for p in pulses]
            flat['wrench_pulses.duration_s'] = [float(p['duration_s']) for p in pulses]
            for field in ('force_n', 'torque_nm'):
                flat[f'wrench_pulses.{field}'] = [float(v) for p in pulses for v in p.get(field, (0.0,) * 3)]
        elif key == 'suspended_load_mass_kg':
            flat[key] = float(value or 0.0)
        elif isinstance(value, bool):
            flat[key] = value
        else:
            flat[key] = float(value)
    return ros_parameters_document(BRIDGE_NODE_NAME, flat)


BUDGET_OVER_DURATION_S = 60.0     # the whole run, start-up to stopped nodes, ends within duration + this
STOP_RESERVE_S = 10.0             # of which kept for stopping the two nodes (SIGINT, then SIGKILL)
EXECUTOR_PERIOD_S = 0.05          # one executor pass (diagnostics) per 50 ms: 20 a second are plenty
TELEMETRY_WAIT_NS = 50_000_000    # the longest wait for telemetry between two checks of RosRun.spin_until
DISCOVERY_SETTLE_S = 0.3          # after the controller's telemetry is matched, before the bridge starts


def run_over_ros(scenario: Scenario, work_dir: Path, *, domain_id: int | None = None,
                 timeout_s: float | None = None, bridge_results: Path | None = None) -> tuple[Recording, float, dict]:
    """Run the scenario over ROS; returns (recording, wall time of the loop (s), extras).

    Every wait is bounded by one deadline: the run ends (complete, or RosTransportError naming what
    it was waiting for and how far it got) within timeout_s (default duration + 60 s) of wall time,
    the nodes stopped included. work_dir receives the two parameter files and the two node logs.
    """
    domain_id = processes.domain_id('experiment') if domain_id is None else domain_id
    run = RosRun(scenario, domain_id, timeout_s)
    files = write_parameter_files(scenario, Path(work_dir), bridge_results)
    bridge = yaml.safe_load(files['bridge'].read_text())[BRIDGE_NODE_NAME]['ros__parameters']
    data, wall_time_s, codes = run.run(files, Path(work_dir))
    recording = recording_from_telemetry(scenario, data)
    lockstep_misses = run.bridge_status.get('lockstep_misses')
    extras = {'transport': 'ros', 'ros_domain_id': domain_id,
              'real_time_factor': scenario.duration_s / wall_time_s if wall_time_s > 0 else None,
              'lockstep_misses': int(lockstep_misses) if lockstep_misses is not None else None,
              'node_exit_codes': codes, 'disturbance_end_s': disturbance_end_s(scenario.plant),
              # the simulated robot the run had: the bridge's parameter file, its defaults where it sets none
              'command_delay_ticks': int(bridge.get('command_delay_ticks', BRIDGE_DEFAULTS['command_delay_ticks'])),
              'friction_residual_fraction': float(bridge['friction_residual_fraction'])}
    replans = telemetry.unpack(data[-1])['replans']                 # the law's count at the last tick
    extras['replans'] = int(replans) if math.isfinite(replans) else None
    recording.extras.update(extras)
    return recording, wall_time_s, extras


def write_parameter_files(scenario: Scenario, work_dir: Path, bridge_results: Path | None) -> dict[str, Path]:
    """work_dir/{controller,bridge}_params.yaml of the scenario; returns {node: file}."""
    work_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, document in (('controller', controller_parameters(scenario)),
                           ('bridge', bridge_parameters(scenario, bridge_results))):
        files[name] = work_dir / f'{name}_params.yaml'
        files[name].write_text(yaml.safe_dump(document, sort_keys=False))
    return files


def recording_from_telemetry(scenario: Scenario, data: np.ndarray) -> Recording:
    """The Recording of one telemetry row per tick, checked to be one row per 1 ms state from t = 0
    (else RosTransportError: a state or its telemetry was lost)."""
    ticks = len(data)
    expected_t_s = np.arange(ticks) * PLANT_DT_S
    t_state = telemetry.unpack_rows(data)['t_s']
    if not np.allclose(t_state, expected_t_s, atol=PLANT_DT_S / 4):
        first_bad = int(np.flatnonzero(~np.isclose(t_state, expected_t_s, atol=PLANT_DT_S / 4))[0])
        raise RosTransportError(f'telemetry is not one tick per 1 ms state from t = 0 (tick {first_bad}: '
                                f't = {t_state[first_bad]:.6f} s); a state or its telemetry was lost')
    t_s, series = telemetry.recording_series(data)
    return recording_for(scenario.controller_config(), t_s, series)


class RosRun:
    """One lockstep run of the two node processes, this process subscribed to the controller's
    telemetry and to /diagnostics (the bridge's status), every wait bounded by the run's deadline."""

    def __init__(self, scenario: Scenario, domain_id: int, timeout_s: float | None):
        """timeout_s: the whole run's wall-time budget, stopping the nodes included (default duration +
        BUDGET_OVER_DURATION_S); more than STOP_RESERVE_S, else RosTransportError."""
        self.default_budget = timeout_s is None
        self.timeout_s = scenario.duration_s + BUDGET_OVER_DURATION_S if self.default_budget else timeout_s
        if not self.timeout_s > STOP_RESERVE_S:
            raise RosTransportError(f'timeout_s {self.timeout_s}: more than the {STOP_RESERVE_S:.0f} s kept for '
                                    'stopping the nodes')
        self.run_deadline = time.monotonic() + self.timeout_s - STOP_RESERVE_S
        self.domain_id = domain_id
        self.ticks = round(scenario.duration_s / PLANT_DT_S)
        self.rows: list[np.ndarray] = []               # telemetry, one row per tick
        self.nodes: processes.NodeGroup | None = None  # the controller and the bridge, once run() starts them
        self.started = self.next_executor_pass_s = 0.0

    @property
    def bridge_status(self) -> dict[str, str]:
        """The bridge's latest diagnostics values ({} before the first)."""
        return self.diagnostics.values(BRIDGE_NODE_NAME)

    def run(self, files: dict[str, Path], work_dir: Path) -> tuple[np.ndarray, float, dict[str, int | None]]:
        """Start the controller, then (its telemetry matched) the bridge; receive every tick; stop both.
        Returns (telemetry rows of the ticks, wall time from the bridge's start to the last row (s),
        the nodes' exit codes)."""
        self.nodes = nodes = processes.NodeGroup(processes.ros_environment(self.domain_id), work_dir)
        processes.use_discovery_range()          # this process's participant too
        self._open_graph()
        try:
            nodes.start('controller', cell.controller_node((files['controller'],)))
            # the telemetry must be matched before the first state exists: start the bridge after
            self.spin_until(lambda: self.subscription.get_publisher_count() >= 1, self.timeout_s,
                            lambda: 'waiting for the controller')
            settle = time.monotonic() + DISCOVERY_SETTLE_S
            self.spin_until(lambda: time.monotonic() > settle, 5.0, lambda: 'letting discovery settle')
            self.started = time.monotonic()
            nodes.start('bridge', cell.bridge_node((files['bridge'],)))
            self.spin_until(lambda: len(self.rows) >= self.ticks, self.timeout_s, self.receiving)
            wall_time_s = time.monotonic() - self.started
            # the bridge's diagnostics once it has stepped its last tick: the final lockstep_misses
            # (waited for by what they say, not for a fixed wall time a slow machine may overrun)
            self.spin_until(lambda: self.bridge_status.get('finished') == 'True', 60.0,
                            lambda: 'waiting for the bridge to finish')
        finally:
            # the controller first, as on the robot: its shutdown stops the robot through the bridge's manager
            codes = nodes.stop(STOP_RESERVE_S / 2 - 1.0)
            self._close_graph()
        return np.vstack(self.rows[:self.ticks]), wall_time_s, codes

    def _open_graph(self) -> None:
        """This process's context and node: the telemetry (reliable, keep all) drained by its own wait
        set, /diagnostics through an executor."""
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from std_msgs.msg import Float64MultiArray

        from sit_controller.ros.diagnostics import DiagnosticsWatch
        from sit_controller.ros.qos import RECORDING_QOS

        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.node = rclpy.create_node('sit_experiment', context=self.context)
        # serialized, and drained by our own wait set: decoding 1000 messages/s, or an executor pass per
        # message, costs more than a loaded core gives this process (rows then arrive slower than lockstep runs)
        self.subscription = self.node.create_subscription(Float64MultiArray, TELEMETRY_TOPIC, lambda raw: None,
                                                          RECORDING_QOS, raw=True, callback_group=rt.DedicatedGroup())
        self.telemetry_waiter = rt.RawSubscriptionWaiter(self.subscription, self.context)
        self.diagnostics = DiagnosticsWatch(self.node)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _close_graph(self) -> None:
        import rclpy
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def spin_until(self, condition, limit_s: float, what) -> None:
        """Take telemetry and spin until condition(); RosTransportError when a node exits or at limit_s
        or the run's deadline, whichever comes first; `what()` says what was awaited and how far it got."""
        entered = time.monotonic()
        deadline = min(entered + limit_s, self.run_deadline)
        while not condition():
            self._check_nodes_alive(what)
            if time.monotonic() > deadline:
                raise RosTransportError(f'timed out after {time.monotonic() - entered:.0f} s {what()}'
                                        f'{self._budget_note(deadline)}')
            self.telemetry_waiter.wait(TELEMETRY_WAIT_NS)
            while (raw := self.telemetry_waiter.take()) is not None:
                self.rows.append(cdr.float64_array_data(raw).copy())
            if time.monotonic() >= self.next_executor_pass_s:
                self.executor.spin_once(timeout_sec=0.0)
                self.next_executor_pass_s = time.monotonic() + EXECUTOR_PERIOD_S

    def _check_nodes_alive(self, what) -> None:
        if self.nodes is not None and (exited := self.nodes.exited(what())):
            raise RosTransportError(exited)

    def _budget_note(self, deadline: float) -> str:
        """' (the run is bounded by ...)' when the run's deadline, not the wait's own limit, ended a wait."""
        if deadline < self.run_deadline:
            return ''
        default = f'duration + {BUDGET_OVER_DURATION_S:.0f} s = ' if self.default_budget else ''
        return f' (the run is bounded by {default}{self.timeout_s:.0f} s)'

    def receiving(self) -> str:
        """What the run waits for while the bridge steps, and how far it got."""
        elapsed_s = time.monotonic() - self.started
        rtf = len(self.rows) * PLANT_DT_S / elapsed_s if elapsed_s > 0 else 0.0
        return (f'receiving {self.ticks} telemetry ticks: {len(self.rows)} received, real-time factor {rtf:.2f}, '
                f"bridge at sim time {self.bridge_status.get('sim_time_s', '?')} s (a loaded machine runs lockstep "
                'slower than real time)')
