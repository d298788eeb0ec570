"""The conditions table of docs/realtime.md is built from one sit-bench result: every condition's
column reads its own keys, a missing figure says so, and --update rewrites only the marked block."""
import json

import pytest

from sit_controller.bench import conditions_table, paired
from sit_controller.bench.cli import LOOP_FIGURES, PAIRED_CONDITIONS

from ros_helpers import ROOT


def result_with(**figures) -> dict:
    return {'command': 'sit-bench --out results/bench.json', 'date_utc': '2026-12-17T16:00:00Z',
            'machine': {'cpus': 2, 'load_average_at_start': [0.5, 0.5, 0.5]}, 'scheduler': 'SCHED_FIFO 10 (chrt)',
            'rt_duration_s': 60.0, **figures}


LOOP_ONLY = result_with(
    rt_latency_us_p50=401.0, rt_latency_us_p99=901.0, rt_deadline_miss_fraction=0.02,
    awake_rt_latency_us_p50=302.0, awake_rt_latency_us_p99=602.0, awake_rt_deadline_miss_fraction=0.001,
    loaded_rt_latency_us_p50=253.0, loaded_rt_latency_us_p99=703.0, loaded_rt_deadline_miss_fraction=0.003)


def _row(table: str, start: str) -> str:
    return next(line for line in table.splitlines() if line.startswith(start))


def test_each_column_reads_its_condition():
    loop_row = _row(conditions_table.table(LOOP_ONLY), '| loop p50')
    assert loop_row.split(' | ')[1:] == ['401 / 901, 2.00%', '302 / 602, 0.10%', '253 / 703, 0.30% |']


def test_missing_figures_are_named_not_measured():
    assert _row(conditions_table.table(LOOP_ONLY), '| floor p50').count('not measured') == 3


def test_the_table_names_the_runs_scheduler_with_its_date():
    table = conditions_table.table(LOOP_ONLY)
    assert 'SCHED_FIFO 10 (chrt)' in table and '2026-12-17T16:00:00Z' in table


def test_every_figure_of_the_table_is_a_figure_sit_bench_reports():
    reported = (set(LOOP_FIGURES) | {f'{ratio}_{q}' for q in ('p50', 'p99')
                                     for ratio in ('rt_latency_over_floor', 'node_path_over_floor_answer')}
                | {f'{condition}_{suffix}' for condition in PAIRED_CONDITIONS for suffix in paired.FIGURES})
    wanted = {prefix + suffix for prefix in conditions_table.CONDITIONS.values()
              for suffixes, _ in conditions_table.ROWS.values() for suffix in suffixes}
    assert wanted <= reported, sorted(wanted - reported)
    rounds = {f'{condition}_{suffix}' for condition in PAIRED_CONDITIONS
              for suffix in conditions_table.ROUND_ROWS.values()}
    assert rounds <= reported, sorted(rounds - reported)


def test_update_replaces_only_the_marked_block(tmp_path):
    document = tmp_path / 'realtime.md'
    document.write_text(f'before\n{conditions_table.BEGIN}\nold table\n{conditions_table.END}\nafter\n')
    result = tmp_path / 'bench.json'
    result.write_text(json.dumps(result_with(awake_node_path_us_p50=55.0, awake_node_path_us_p99=140.0)))
    conditions_table.main([str(result), '--update', str(document)])
    text = document.read_text()
    assert text.startswith('before\n') and text.endswith(f'{conditions_table.END}\nafter\n')
    assert 'old table' not in text and '55 / 140' in text
    with pytest.raises(SystemExit):
        conditions_table.update(tmp_path / 'bench.json', 'no markers there')


def test_the_document_has_one_marked_block():
    text = (ROOT / 'docs' / 'realtime.md').read_text()
    assert text.count(conditions_table.BEGIN) == 1 and text.count(conditions_table.END) == 1
