"""`sit-plot BAG --out DIR`: the paper's figures (experiment.plots.plot_recording, as sit-experiment
draws them) from a controller log or any bag holding the controller's telemetry topic.

The Recording's series come from the telemetry ticks (layout sit_controller.ros.loop.telemetry), on one
time axis with t = 0 at the last arming; a bag with several armings has a gap (a NaN row) before each
later arming, so that no line joins two armings. Limits,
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
    t_s, series = armings_apart(np.array(rows))
    config = ControllerConfig.from_parameters(parameters or {})
    recording = recording_for(config, t_s, series, extras={'bag': str(reader.path), 'parameters': source})
    return recording, source


def armings_apart(rows: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t_s - the last arming's instant, Recording series) of telemetry rows, with a NaN row (False
    for flags) inserted before every arming but the first."""
    from sit_controller.ros.loop import telemetry

    t_since_s, series = telemetry.recording_series(rows)
    t_state_s = telemetry.unpack_rows(rows)['t_s']
    starts = telemetry.arming_starts(t_since_s)
    last = starts[-1] if starts.size else 0
    t_s = t_state_s - (t_state_s[last] - t_since_s[last])
    gaps = starts[starts > 0]
    series = {name: np.insert(values, gaps, False if values.dtype == bool else np.nan, axis=0)
              for name, values in series.items()}
    return np.insert(t_s, gaps, np.nan), series


def main(argv: list[str] | None = None) -> int:
    """`sit-plot BAG --out DIR`: write the figures and print their paths; returns 0, or 1 if the bag is
    unreadable."""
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
