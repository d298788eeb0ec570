"""The accept rule of franka_ros2's effort forwarder (JointGroupEffortController) for one command: it
applies a command of exactly joint_count finite values; one of another size it rejects (controller_manager
then deactivates it), one with a NaN or an infinity it drops, holding the previous command. The simulated
forwarder (sim_bridge.forwarder) and the command guard (ros.robot_stop.guard) judge commands by it."""
from __future__ import annotations

import enum

import numpy as np

from sit_controller.core.joint_vectors import all_finite


class CommandFault(enum.StrEnum):
    """Why the forwarder would not apply a command."""

    WRONG_SIZE = 'wrong_size'       # unreadable (None), or not joint_count values
    NON_FINITE = 'non_finite'       # a NaN or an infinity among them


def command_fault(values, joint_count: int) -> CommandFault | None:
    """None if the forwarder applies `values` (joint_count finite numbers), else why not; `values` None
    (unreadable) is judged as the wrong size."""
    if values is None or len(values) != joint_count:
        return CommandFault.WRONG_SIZE
    if not all_finite(np.asarray(values, dtype=float)):
        return CommandFault.NON_FINITE
    return None
