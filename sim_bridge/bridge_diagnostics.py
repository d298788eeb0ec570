"""The bridge's /diagnostics: what it reports of the forwarder, the plant and the loop (sim_bridge.bridge_node)."""
from __future__ import annotations

import time

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray

from sit_controller.contract.health import Level
from sit_controller.ros import diagnostics

LOCKSTEP_MISSES_ERROR = 3          # lockstep: consecutive unanswered states reported as the controller gone


def tick_stamp(t_s: float, dt_s: float) -> tuple[int, int]:
    """(sec, nanosec) of sim time rounded to the tick: t = k dt_s, no float drift."""
    return divmod(round(round(t_s / dt_s) * dt_s * 1e9), 1_000_000_000)


def diagnostic_values(bridge) -> dict:
    """The bridge's diagnostic key-values: mode, sim and wall time, the forwarder's status, the plant's
    clipped and rate-limited ticks, latency percentiles, deadline misses, matched command publishers."""
    wall_s = time.monotonic() - bridge._started_wall
    values = {'mode': bridge.mode, 'on_command_loss': bridge.parameter_values['on_command_loss'],
              'sim_time_s': bridge.plant.time_s, 'wall_time_s': wall_s,
              'real_time_factor': bridge.plant.time_s / max(wall_s, 1e-9), **bridge.forwarder.status(),
              'clipped_ticks': bridge.plant.clipped_ticks, 'rate_limited_ticks': bridge.plant.rate_limited_ticks,
              'finished': bridge.finished}
    if (latency := bridge.loop_stats.latency.values()).size:
        values.update({f'latency_us_p{p}': round(float(np.percentile(latency, p)) / 1e3, 1) for p in (50, 99)})
    values['deadline_misses'] = bridge.loop_stats.counts['deadline_misses']
    values['command_publishers'] = bridge.command_sub.get_publisher_count()   # as matched here
    values.update({key: bridge.counts[key] for key in ('steps', 'lockstep_misses', 'overruns')})
    return values


def diagnostic_array(bridge) -> DiagnosticArray:
    """One DiagnosticStatus of the simulated FR3, its level from the forwarder's health, stamped in sim time."""
    values = diagnostic_values(bridge)
    level, message = bridge.forwarder.health(LOCKSTEP_MISSES_ERROR if bridge.mode == 'lockstep' else None)
    message = 'finished' if level is Level.OK and bridge.finished else message
    sec, nanosec = tick_stamp(bridge.plant.time_s, bridge.dt_s)
    return diagnostics.array(diagnostics.status(f'{bridge.get_name()}: simulated FR3', 'mujoco_fr3', level, message,
                                                values), Time(sec=sec, nanosec=nanosec))
