"""`sit-plot BAG --out DIR`: the paper's figures (experiment.plots.plot_recording, as sit-experiment
draws them) from a controller log or any bag holding the controller's telemetry topic.

The Recording's series come from the telemetry ticks (layout sit_controller.ros.telemetry); limits,
omega, the horizon and the Theorem-1 bound from the recorded parameters (the first parameters
message), else from --params-file, else the defaults (said in the figure title).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sit_controller.bag.controller_log import controller_topics, parameters_file, recorded_parameters
from sit_controller.bag.reader import BagError, BagReader
from sit_controller.experiment.recording import Recording, recording_for


def recording_from_bag(bag: str | Path, params_file: str | Path | None = None) -> tuple[Recording, str]:
    """(Recording with t = 0 at the last arming, where its parameters came from)."""
    from sit_controller.core.config import ControllerConfig
    from sit_controller.ros import telemetry

    reader = BagReader(bag)
    roles = controller_topics(reader)
    rows, parameters, source = [], None, 'defaults'
    if params_file is not None:
        parameters = parameters_file(params_file)
        source = str(params_file)
    topics = [roles['telemetry']] + ([roles['parameters']] if 'parameters' in roles and parameters is None else [])
    for message, msg in reader.decoded(topics):
        if message.topic == roles['telemetry']:
            rows.append(msg.data)
        elif parameters is None:
            parameters, source = recorded_parameters(msg.data), 'recorded'
    if not rows:
        raise BagError(f"{reader.path}: telemetry topic '{roles['telemetry']}' has no messages")
    t_s, series = telemetry.recording_series(np.array(rows))
    config = ControllerConfig.from_parameters(parameters or {})
    recording = recording_for(config, t_s, series, extras={'bag': str(reader.path), 'parameters': source})
    return recording, source


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='sit-plot', description=__doc__.split('\n\n')[0])
    parser.add_argument('bag', help='bag directory or .mcap file')
    parser.add_argument('--out', required=True, help='output directory for the PNG figures')
    parser.add_argument('--params-file', help='parameters if the bag has none recorded (ROS params-file YAML)')
    args = parser.parse_args(argv)
    from sit_controller.experiment.plots import plot_recording
    try:
        recording, source = recording_from_bag(args.bag, args.params_file)
    except (BagError, ValueError, OSError) as err:
        print(f'sit-plot: {err}', file=sys.stderr)
        return 1
    title = f'{Path(args.bag).name} (parameters: {source})'
    for path in plot_recording(recording, Path(args.out), title):
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
