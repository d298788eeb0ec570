"""The controller node's arming rules, in one place for the node and the offline replay (pure: no rclpy).

    first arming        the reference as configured (its point-to-point parts from their configured start)
    every later arming  a re-arming: the reference starts at the present posture (`from_present`)
    disarm              the law stops commanding and its rate limiter forgets: the next command starts
                        from zero (stale states, a fault, a stamp gap, a refused arming, another commander)
    ~/rearm while armed no disarm before it: the limiter keeps its history (u continuous)

The node carries out its supervisor's ARM and DISARM with `arm` and `disarm`; the offline replay
(bag.replay) arms where the recorded telemetry shows an arming with `arm_as_recorded`, told by the
log whether the node disarmed before it.
"""
from __future__ import annotations

import numpy as np

from sit_controller.core.controller import TrackingController


class ArmingTracker:
    """Arms and disarms one law (a core TrackingController: the protocol and its limiter) by the rules
    above; `armings` counts the armings done."""

    def __init__(self, law: TrackingController):
        self.law = law
        self.armings = 0

    @property
    def from_present(self) -> bool:
        """Whether the next arming is a re-arming (every one after the first)."""
        return self.armings > 0

    def arm(self, t_s: float, q: np.ndarray, dq: np.ndarray) -> None:
        """Arm the law on the state (t_s, q, dq). A ConfigError of the law (its reference cannot be
        followed from there) propagates, and the arming does not count."""
        self.law.arm(t_s, q, dq, from_present=self.from_present)
        self.armings += 1

    def disarm(self) -> None:
        """The law stops commanding; its next command starts from zero."""
        self.law.disarm()

    def arm_as_recorded(self, t_s: float, q: np.ndarray, dq: np.ndarray, *, disarmed_before: bool,
                        u_before: np.ndarray | None) -> None:
        """An arming read from the node's log, on the recorded state (t_s, q, dq).

        disarmed_before (states went unanswered since the last command: the node's stale or fault
        disarm), or no command before it (u_before None: the start of the log): the command starts
        from zero. Otherwise it was a ~/rearm while armed and u continues: from this law's own last
        command, or from u_before (the recorded last command, Nm) if this law was not running yet."""
        if disarmed_before or u_before is None:
            self.disarm()
        elif not self.law.armed:
            self.law.limiter.reset(u_before)
        self.arm(t_s, q, dq)
