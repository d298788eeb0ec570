"""python -m sit_controller.core.warmup [PARAMS_FILE ...]: compile every kernel of the core now.

numba compiles a kernel on its first call (about 10 s for all of them here) and caches the machine
code (sit_controller.core.jit); `make` runs this once after installing, so that no node and no
test pays the compilation on its first tick. Default: the joint- and task-space parameter files
of config/ (sit_controller.paths: the checkout's or the installed one), which between them reach
every kernel.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from sit_controller.core.config import ControllerConfig
from sit_controller.core.joint_vectors import all_finite, any_nonzero, extend_envelope
from sit_controller.core.law import SitController
from sit_controller.core.params_file import read_node_parameters
from sit_controller.core.saturation import InputLimiter
from sit_controller.paths import config_dir

CONFIG_DIR = config_dir()
DEFAULT_FILES = (CONFIG_DIR / 'controller_joint_space.yaml', CONFIG_DIR / 'controller_task_space.yaml')


def warm_up(params_files=DEFAULT_FILES) -> float:
    """Load or compile the kernels that these controller parameter files use; returns seconds taken."""
    started = time.monotonic()
    for path in params_files:
        SitController(ControllerConfig.from_parameters(read_node_parameters(path))).warm_up()
    InputLimiter(np.ones(1), np.ones(1), 1e-3).apply(np.zeros(1))     # the plant's limiter
    vector = np.zeros(1)                                               # the bridge's forwarder and plant
    all_finite(vector)
    any_nonzero(vector)
    extend_envelope(vector, vector, vector, vector, vector, vector)
    return time.monotonic() - started


def run_warm_up(warm_up_files, what: str, argv: list[str] | None = None) -> int:
    """A warm-up's command line: warm_up_files(the parameter files of argv, default DEFAULT_FILES),
    its time printed as `<what> ready in ...`; returns 0."""
    files = [Path(a) for a in (sys.argv[1:] if argv is None else argv)] or list(DEFAULT_FILES)
    print(f'{what} ready in {warm_up_files(files):.1f} s')
    return 0


def main(argv: list[str] | None = None) -> int:
    """Compile and load the kernels for the given parameter files (default: the shipped ones); returns 0."""
    return run_warm_up(warm_up, 'core kernels', argv)


if __name__ == '__main__':
    sys.exit(main())
