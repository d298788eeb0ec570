"""sit-compare SCENARIO... --out DIR: every applicable controller on every scenario, side by side.

Writes DIR/comparison.json ({'provenance': {...}, 'results': {scenario: {controller: summary}}},
summary = metrics.summarize of the run), DIR/comparison.md (the table: errors per task, each in its
unit) and the figures of plots.plot_comparison; progress on stderr when it is a terminal (tqdm). A controller that
refuses a scenario (ConfigError) is reported with its error instead of a summary.
"""
from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

from tqdm import tqdm

from sit_controller.core.param_spec import ConfigError
from sit_controller.experiment.metrics import summarize
from sit_controller.experiment.plots import plot_comparison
from sit_controller.experiment.runner import CONTROLLER_FACTORIES, applicable_controllers, run_in_process
from sit_controller.experiment.scenario import load_scenario

# (summary key, column title, format); settle_time_s_per_task is {task: s}, shown as
# 'position / posture / joints' in task space; a key the summary lacks shows '-'.
TABLE_COLUMNS = (
    ('settle_time_s', 'settle [s]', 'time'),
    ('settle_time_s_per_task', 'settle pos / posture / joints [s]', 'times'),
    ('max_joints_err_after_T_rad', 'max joint err after T [rad]', '{:.3g}'),
    ('max_pos_err_after_T_m', 'max pos err after T [mm]', 'mm'),
    ('max_posture_err_after_T', 'max posture err after T', '{:.3g}'),
    ('final_err', 'final err', '{:.3g}'),
    ('max_pos_violation_rad', 'q violation [rad]', '{:.3g}'),
    ('max_vel_violation_rad_s', 'dq violation [rad/s]', '{:.3g}'),
    ('max_torque_ratio', 'max abs(u)/u_max', '{:.2f}'),
    ('max_torque_rate_nm_s', 'max du/dt [Nm/s]', '{:.0f}'),
    ('saturation_fraction_after_T', 'saturated after T', '{:.0%}'),
    ('rate_limited_fraction_before_T', 'rate-limited before T', '{:.1%}'),
    ('rate_limited_fraction_after_T', 'rate-limited after T', '{:.0%}'),
    ('barrier_breaches', 'breaches', '{}'),
    ('replans', 'replans', '{}'),
    ('recovered_within_s', 'recovered within [s]', 'time'),
    ('command_delay_ticks', 'delay [ticks]', '{}'),
    ('friction_residual_fraction', 'friction residual', '{:g}'),
)
PER_TASK_ORDER = ('position', 'posture', 'joints')
_MISSING = object()


def _value(summary: dict, key: str):
    """A column's value (max_joints_err_after_T_rad: the joints task's entry of max_err_after_T_per_task;
    recovered_within_s: '-' without a disturbance)."""
    if key == 'max_joints_err_after_T_rad':
        return summary.get('max_err_after_T_per_task', {}).get('joints', _MISSING)
    if key == 'recovered_within_s' and summary.get('disturbance_end_s') is None:
        return _MISSING                     # no disturbance: nothing to recover from
    return summary.get(key, _MISSING)


def _cell(value, fmt: str) -> str:
    if value is _MISSING:
        return '-'
    if fmt == 'times':
        if len(value) < 2:
            return '-'                      # joint space: the one task is the headline settle
        return ' / '.join(_cell(value[name], 'time') for name in PER_TASK_ORDER if name in value)
    if value is None:
        return 'never' if fmt == 'time' else '-'
    if fmt == 'time':
        return f'{value:.3f}'
    if fmt == 'mm':
        return f'{1000.0 * value:.2f}'
    return fmt.format(value)


def markdown_table(results: dict) -> str:
    """One row per scenario and controller with the TABLE_COLUMNS of its summary."""
    head = '| scenario | controller | ' + ' | '.join(title for _, title, _ in TABLE_COLUMNS) + ' |'
    lines = [head, '|' + '---|' * (len(TABLE_COLUMNS) + 2)]
    for scenario, runs in results.items():
        for controller, summary in runs.items():
            if 'error' in summary:
                cells = [f'refused: {summary["error"]}'] + [''] * (len(TABLE_COLUMNS) - 1)
            else:
                cells = [_cell(_value(summary, key), fmt) for key, _, fmt in TABLE_COLUMNS]
            lines.append(f'| {scenario} | {controller} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines) + '\n'


def provenance(argv: list[str], prog: str = 'sit-compare') -> dict:
    """Where the numbers come from: the command line, the commit (and whether the tree was dirty)."""
    root = Path(__file__).resolve().parents[2]

    def git(*args):
        try:
            return subprocess.run(['git', *args], cwd=root, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return None
    status = git('status', '--porcelain', '--untracked-files=no')
    return {'command': f'{prog} ' + ' '.join(argv), 'commit': git('rev-parse', 'HEAD'),
            'tree_dirty': bool(status) if status is not None else None, 'python': platform.python_version(),
            'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())}


def main(argv: list[str] | None = None) -> int:
    """`sit-compare SCENARIO... --out DIR`: every controller on every scenario; the JSON table and figures."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog='sit-compare', description=__doc__.splitlines()[0])
    parser.add_argument('scenarios', type=Path, nargs='+', help='scenario YAML files (config/experiments/*.yaml)')
    parser.add_argument('--out', type=Path, required=True, help='output directory')
    parser.add_argument('--controllers', default=','.join(CONTROLLER_FACTORIES),
                        help='comma-separated subset of ' + ', '.join(CONTROLLER_FACTORIES) + ' (default: all)')
    parser.add_argument('--no-plots', action='store_true', help='write comparison.json and comparison.md only')
    args = parser.parse_args(argv)
    wanted = [name.strip() for name in args.controllers.split(',') if name.strip()]
    unknown = sorted(set(wanted) - set(CONTROLLER_FACTORIES))
    if unknown:
        parser.error(f'unknown controller(s) {unknown}; known: {sorted(CONTROLLER_FACTORIES)}')
    try:
        scenarios = [load_scenario(path) for path in args.scenarios]
    except ConfigError as err:
        print(f'sit-compare: {err}', file=sys.stderr)
        return 2
    plan = [(sc, [c for c in applicable_controllers(sc) if c in wanted]) for sc in scenarios]
    bar = tqdm(total=sum(len(controllers) for _, controllers in plan), unit='run', file=sys.stderr, disable=None)
    results: dict[str, dict] = {}
    figures: list[Path] = []
    args.out.mkdir(parents=True, exist_ok=True)
    for scenario, controllers in plan:
        runs, recordings = {}, {}
        for controller in controllers:
            bar.set_postfix_str(f'{scenario.name} / {controller}')
            try:
                recording, wall_time_s = run_in_process(scenario, controller)
            except ConfigError as err:
                runs[controller] = {'scenario': scenario.name, 'controller': controller, 'error': str(err)}
            else:
                recordings[controller] = recording
                runs[controller] = summarize(recording, scenario=scenario.name, controller=controller,
                                             tolerance=scenario.tolerance, wall_time_s=wall_time_s)
            bar.update()
        results[scenario.name] = runs
        if recordings and not args.no_plots:
            figures += plot_comparison(recordings, args.out, scenario.name)
    bar.close()
    document = {'provenance': provenance(argv), 'results': results}
    (args.out / 'comparison.json').write_text(json.dumps(document, indent=2) + '\n')
    figure_list = ''.join(f'- [{p.name}]({p.name})\n' for p in figures)
    (args.out / 'comparison.md').write_text(
        f'# Controller comparison\n\n`{document["provenance"]["command"]}` at commit '
        f'`{document["provenance"]["commit"]}`\n\n' + markdown_table(results)
        + (f'\nFigures:\n\n{figure_list}' if figures else ''))
    print(markdown_table(results))
    print(f'wrote {args.out / "comparison.json"}, {args.out / "comparison.md"} and {len(figures)} figures')
    return 0


if __name__ == '__main__':
    sys.exit(main())
