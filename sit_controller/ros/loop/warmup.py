"""python -m sit_controller.ros.loop.warmup [PARAMS_FILE ...]: compile the controller node's own kernels now.

The node compiles, at construction, its own compiled entries (`ros.loop.raw_state.RawStateJudge`:
gather_known_state; `ros.loop.good_path.GoodPath`: good_path_tick; `ros.decisions.state_input.StateInput`:
stamp_rule.take_state) beside the core's (`core.warmup`). A first start after an install or an edit
of a kernel source would compile them for seconds (8 s on this project's VM) before its first command;
`make` runs this after `core.warmup` so that it loads them from numba's cache. Default: the shipped
joint- and task-space parameter files (`core.warmup`).
"""
from __future__ import annotations

import sys
import time

from sit_controller.core.config import ControllerConfig
from sit_controller.core.law import SitController
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.warmup import DEFAULT_FILES, run_warm_up
from sit_controller.ros.decisions.state_input import StateInput
from sit_controller.ros.loop import cdr
from sit_controller.ros.loop.good_path import GoodPath
from sit_controller.ros.loop.raw_state import RawStateJudge


def warm_up(params_files=DEFAULT_FILES) -> float:
    """Build the fast path's judgement and good path as the node does for each parameter file (which
    compiles or loads their entries); returns the seconds taken."""
    started = time.monotonic()
    for path in params_files:
        config = ControllerConfig.from_parameters(read_node_parameters(path))
        lim = config.limits
        state_input = StateInput(config.joint_names, lim.q_min_rad, lim.q_max_rad, lim.dq_max_rad_s, max_gap_s=1.0)
        controller = SitController(config, measured=state_input.held)
        judge = RawStateJudge()                     # compiles its entry at construction
        if controller.table_arguments() is not None:
            GoodPath(judge, state_input, controller, cdr.Float64ArrayEncoder(len(config.joint_names)).data)
    return time.monotonic() - started


def main(argv: list[str] | None = None) -> int:
    """Compile and load the node's kernels for the given parameter files (default: the shipped ones); returns 0."""
    return run_warm_up(warm_up, 'controller node kernels', argv)


if __name__ == '__main__':
    sys.exit(main())
