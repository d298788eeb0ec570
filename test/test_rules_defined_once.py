"""Each shared rule of the production code is defined in one module (docs/architecture.md): the QoS
profiles are built in ros/qos.py (the live topics) and bag/qos.py (a bag's), diagnostics are built by
ros/diagnostics.py, the topic names are contract/topics.py's, and enums of strings are StrEnum. The
syntax tree of every module is searched, so a copy anywhere fails here."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from sit_controller.contract import topics

ROOT = Path(__file__).resolve().parents[1]
MODULES = sorted(p for package in ('sit_controller', 'sim_bridge') for p in (ROOT / package).rglob('*.py'))
TOPIC_NAMES = {value for name, value in vars(topics).items() if name.endswith('_TOPIC')}


def where(path: Path) -> str:
    return str(path.relative_to(ROOT))


def calls_of(tree: ast.AST, name: str) -> list[int]:
    """Lines that call `name(...)` (a bare name or an attribute)."""
    return [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Call)
            and (getattr(node.func, 'id', None) == name or getattr(node.func, 'attr', None) == name)]


def found(builder: str) -> set[str]:
    return {where(p) for p in MODULES if calls_of(ast.parse(p.read_text()), builder)}


def test_qos_profiles_are_built_only_in_ros_qos_or_bag_qos():
    assert found('QoSProfile') == {'sit_controller/ros/qos.py', 'sit_controller/bag/qos.py'}


@pytest.mark.parametrize('builder', ['DiagnosticStatus', 'KeyValue'])
def test_diagnostics_are_built_in_one_module(builder):
    assert found(builder) == {'sit_controller/ros/diagnostics.py'}


def test_topic_names_are_written_out_in_the_contract_only():
    literal = {where(p) for p in MODULES for node in ast.walk(ast.parse(p.read_text()))
               if isinstance(node, ast.Constant) and node.value in TOPIC_NAMES}
    assert literal == {'sit_controller/contract/topics.py'}


def test_enums_of_strings_are_str_enums():
    mixed = [f'{where(p)}:{node.lineno}' for p in MODULES for node in ast.walk(ast.parse(p.read_text()))
             if isinstance(node, ast.ClassDef) and any(getattr(base, 'id', None) == 'str' for base in node.bases)]
    assert mixed == []


def test_the_forwarders_accept_rule_is_judged_by_one_function():
    users = {where(p) for p in MODULES if calls_of(ast.parse(p.read_text()), 'command_fault')}
    assert users == {'sim_bridge/forwarder.py', 'sit_controller/ros/robot_stop/guard.py'}


def compares_naming(tree: ast.AST, fragments: tuple[str, ...]) -> list[int]:
    """Lines of comparisons that read a name or attribute containing one of fragments."""
    def names(node):
        return {getattr(sub, 'id', '') or getattr(sub, 'attr', '') for sub in ast.walk(node)}
    return [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Compare)
            and any(fragment in name for name in names(node) for fragment in fragments)]


@pytest.mark.parametrize('fragments', [('max_gap', 'MAX_GAP'), ('t_last', 'T_LAST')])
def test_the_stamp_rule_is_compared_in_one_kernel(fragments):
    """The stamp's order and its stale gap are judged by ros/decisions/stamp_rule.py alone (the good
    path's one call and StateInput's judgement both call it)."""
    users = {where(p) for p in MODULES if compares_naming(ast.parse(p.read_text()), fragments)}
    assert users == {'sit_controller/ros/decisions/stamp_rule.py'}


def test_the_laws_tick_kernels_are_entered_through_its_table():
    """sit_tick and joint_sit_tick are called by core/law_table.py's law_tick_on_table (and by each
    other in core/law_tick.py), which SitController compiles once and the good path calls."""
    users = {where(p) for name in ('sit_tick', 'joint_sit_tick') for p in MODULES
             if calls_of(ast.parse(p.read_text()), name)}
    assert users == {'sit_controller/core/law_table.py', 'sit_controller/core/law_tick.py'}
    entries = [(where(p), node.lineno) for p in MODULES for node in ast.walk(ast.parse(p.read_text()))
               if isinstance(node, ast.Call) and node.lineno in calls_of(node, 'compiled_entry')
               and 'law_tick_on_table' in ast.unparse(node.args[0])]
    assert [module for module, _ in entries] == ['sit_controller/core/law.py']


def test_the_laws_buffer_list_is_written_out_once():
    """The law's buffer rows are named in core/law_table.py only: every other module takes the table."""
    from sit_controller.core.law_table import LAW_BUFFERS
    rows = {name for name, _, _ in LAW_BUFFERS}
    naming = {where(p) for p in MODULES for node in ast.walk(ast.parse(p.read_text()))
              if isinstance(node, ast.Constant) and node.value in rows}
    assert naming == {'sit_controller/core/law_table.py'}
