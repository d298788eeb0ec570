"""/diagnostics of every node: `status()` builds a DiagnosticStatus from a Level (the one vocabulary,
sit_controller.contract.health), a message and key-values, `array()` the message of one; the controller
node's own status, one DiagnosticStatus 'sit_controller: control loop'; and the one reader:
`status_values()` of a received status, `DiagnosticsWatch` the latest values of each node (the experiment's
ROS runner, the soak and the tests watch the nodes through it).

Level and message: the supervisor's life cycle first (fault latched, stale: ERROR; not armed:
WARN), then a barrier breach (WARN), then a logging failure (WARN), else OK 'armed'. Values: the
law's margins and counters, the state judgement's counters (every one, 0 if it never fired), the
node's counters, the bag's state.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from sit_controller.contract.health import Level
from sit_controller.contract.topics import DIAGNOSTICS_TOPIC
from sit_controller.ros.decisions.state_verdicts import COUNTERS as STATE_COUNTERS

LEVELS = {Level.OK: DiagnosticStatus.OK, Level.WARN: DiagnosticStatus.WARN, Level.ERROR: DiagnosticStatus.ERROR}
"""DiagnosticStatus's level byte of each Level."""


def status(name: str, hardware_id: str, level: Level, message: str, values: Mapping[str, Any]) -> DiagnosticStatus:
    """One DiagnosticStatus: the level's byte, the message, each value as KeyValue(key, str(value)) in order."""
    built = DiagnosticStatus(name=name, hardware_id=hardware_id, level=LEVELS[level], message=message)
    built.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    return built


class LoopRate:
    """Ticks per second of the steady clock between two reports."""

    def __init__(self, now_s: float):
        self._ticks, self._t_s = 0, now_s

    def rate_hz(self, ticks: int, now_s: float) -> float:
        """Ticks per second since the previous call: (ticks - ticks_prev) / (now_s - now_prev_s)."""
        rate = (ticks - self._ticks) / max(now_s - self._t_s, 1e-9)
        self._ticks, self._t_s = ticks, now_s
        return rate


def controller_status(name: str, controller, state_input, supervisor, counts, *, rate_hz: float, age_s: float,
                      bag, log_error: str, state_publishers: int) -> DiagnosticStatus:
    """The status of one report (see the module docstring)."""
    c, lim = controller, controller.config.limits
    q, dq = state_input.q, state_input.dq
    values = {
        'armed': c.armed, 'loop_rate_hz': rate_hz, 'state_age_s': age_s,
        't_since_arming_s': (state_input.t_s - c.t_armed_s) if c.armed else 0.0,
        'barrier_margin': c.barrier_margin, 'zeta_over_omega': c.zeta_norm / c.omega,
        'breach_ticks': c.breach_ticks, 'breach_events': c.breach_events, 'xi_norm': c.constraints.xi_norm,
        'min_position_margin_rad': float(np.min(np.minimum(q - lim.q_min_rad, lim.q_max_rad - q))),
        'min_velocity_margin_rad_s': float(np.min(lim.dq_max_rad_s - np.abs(dq))),
        'log_enabled': bag is not None,
        'state_publishers': state_publishers,     # matched with the state subscription: a driver is there
    }
    if bag:
        values['log_dropped_messages'] = bag.dropped
        values['log_messages_queued'], values['log_messages_written'], values['log_messages_on_disk'] = bag.progress()
    values['log_error'] = log_error
    values['fault'] = ','.join(supervisor.faults)
    values['supervisor_state'] = supervisor.mode
    values['unknown_joint_names_ignored'] = state_input.messages_with_unknown_names
    values['unknown_joint_names'] = ','.join(state_input.unknown_names)
    values.update(sorted(counts.items()))
    for key in STATE_COUNTERS:                 # every state-judgement counter, 0 if it never fired
        values.setdefault(key, counts[key])
    level, message = supervisor.status()
    if level is Level.OK and c.in_breach:
        level, message = Level.WARN, 'barrier breach: |zeta| at the margin floor'
    if level is Level.OK and log_error:
        level, message = Level.WARN, f'armed; logging failed: {log_error}'
    return status(f'{name}: control loop', 'sit_controller', level, message, values)


def array(one: DiagnosticStatus, stamp) -> DiagnosticArray:
    """A DiagnosticArray of one status, stamped `stamp`."""
    message = DiagnosticArray(status=[one])
    message.header.stamp = stamp
    return message


def node_of(one: DiagnosticStatus) -> str:
    """The publishing node's name: the status name up to its ':' ('sim_bridge: simulated FR3' -> 'sim_bridge')."""
    return one.name.split(':')[0]


def status_values(one: DiagnosticStatus) -> dict[str, Any]:
    """key -> value (text) of a received status, with '_level' (its level as an int) and '_message'."""
    values: dict[str, Any] = {kv.key: kv.value for kv in one.values}
    level = one.level
    values['_level'] = int.from_bytes(level, 'little') if isinstance(level, bytes) else int(level)
    values['_message'] = one.message
    return values


class DiagnosticsWatch:
    """The latest /diagnostics values of each node (node_of -> (arrival time on `clock` (s), status_values)),
    from a subscription on `node`, whose executor the caller spins."""

    def __init__(self, node, topic: str = DIAGNOSTICS_TOPIC, clock: Callable[[], float] = time.monotonic):
        self.latest: dict[str, tuple[float, dict[str, Any]]] = {}
        self._clock = clock
        self.subscription = node.create_subscription(DiagnosticArray, topic, self.on_array, 10)

    def on_array(self, message: DiagnosticArray) -> None:
        """Keep each status of the array as its node's latest."""
        now_s = self._clock()
        for one in message.status:
            self.latest[node_of(one)] = (now_s, status_values(one))

    def values(self, node_name: str) -> dict[str, Any]:
        """The latest values of node_name's status ({} before its first)."""
        return self.latest.get(node_name, (0.0, {}))[1]
