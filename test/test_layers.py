"""The import directions of docs/architecture.md hold: every module of sit_controller and sim_bridge
is parsed (its AST, function-level imports included) and checked against the table there, which is
read from the document itself (the rules cannot drift from the map). No module imports another's
`_private` names."""
from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('sit_controller', 'sim_bridge')
ARCHITECTURE = ROOT / 'docs' / 'architecture.md'
TABLE_TITLE = '## Import directions'
NAME = re.compile(r'`([A-Za-z_][\w.]*)`')


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def project_modules() -> dict[str, Path]:
    return {module_name(p): p for package in PACKAGES for p in sorted((ROOT / package).rglob('*.py'))}


def import_rules(text: str) -> list[tuple[list[str], list[str]]]:
    """[(subjects, forbidden)] from the markdown table under TABLE_TITLE: the backticked names of its
    first and second column."""
    section = text.split(TABLE_TITLE, 1)[1].split('\n## ', 1)[0]
    rules = []
    for line in section.splitlines():
        cells = [cell.strip() for cell in line.strip().strip('|').split('|')] if line.startswith('|') else []
        if len(cells) >= 2 and NAME.search(cells[0]):
            rules.append((NAME.findall(cells[0]), NAME.findall(cells[1])))
    return rules


def within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + '.')


def imports(tree: ast.AST, module: str, is_package: bool) -> list[tuple[int, str, list[str]]]:
    """(line, imported module, names taken from it) of every import statement, anywhere in the tree."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ''
            if node.level:                                   # relative: resolve against this package
                package = module.split('.') if is_package else module.split('.')[:-1]
                package = package[:len(package) - node.level + 1]
                base = '.'.join(package + ([base] if base else []))
            found.append((node.lineno, base, [alias.name for alias in node.names]))
    return found


def violations(module: str, source: str, rules, is_package: bool = False) -> list[str]:
    """'module:line imports X (forbidden: rule)' for each import against the rules that apply to module."""
    forbidden = [name for subjects, names in rules if any(within(module, s) for s in subjects) for name in names]
    found = []
    for line, imported, names in imports(ast.parse(source), module, is_package):
        # `from a import b` takes module a.b when b is a submodule: check both
        candidates = [imported] + [f'{imported}.{name}' for name in names]
        for rule in forbidden:
            if any(within(candidate, rule) for candidate in candidates):
                found.append(f'{module}:{line} imports {imported} {names or ""} (forbidden: {rule})')
                break
    return found


RULES = import_rules(ARCHITECTURE.read_text())
MODULES = project_modules()


def test_the_table_names_only_modules_that_exist():
    assert len(RULES) >= 8, RULES
    for subjects, forbidden in RULES:
        for name in subjects + forbidden:
            assert importlib.util.find_spec(name) is not None, f'{ARCHITECTURE.name}: no module {name}'


@pytest.mark.parametrize('module', sorted(MODULES))
def test_module_keeps_to_the_import_directions(module):
    path = MODULES[module]
    assert violations(module, path.read_text(), RULES, path.name == '__init__.py') == []


def test_the_check_catches_a_core_module_importing_rclpy_even_inside_a_function():
    source = 'import numpy as np\n\ndef tick():\n    from rclpy.node import Node\n    return Node\n'
    found = violations('sit_controller.core.saturation', source, RULES)
    assert len(found) == 1 and 'rclpy' in found[0] and ':4 ' in found[0]
    assert violations('sit_controller.core.law', 'from ..ros import controller_node\n', RULES)   # relative
    assert violations('sit_controller.bag.replay', 'from sit_controller.ros import controller_node\n', RULES)
    assert violations('sit_controller.ros.decisions.arming', 'import rclpy\n', RULES)   # node and replay
    assert not violations('sit_controller.bench.cli', 'import rclpy\n', RULES)
    assert violations('sim_bridge.forwarder', 'from sim_bridge.plant import Fr3Plant\n', RULES)   # no simulator


def test_the_check_holds_each_folder_of_ros_to_its_rule():
    assert violations('sit_controller.ros.decisions.supervisor', 'from rclpy.node import Node\n', RULES)
    assert violations('sit_controller.ros.decisions.supervisor', 'from sit_controller.ros.loop import rt\n', RULES)
    assert violations('sit_controller.ros.loop.transport', 'from sit_controller.ros import controller_node\n', RULES)
    assert violations('sit_controller.ros.loop.rt', 'from sit_controller.ros.parameters import declaration\n', RULES)
    assert violations('sit_controller.ros.robot_stop.controller_stop', 'import sit_controller.ros.command_guard\n',
                      RULES)
    assert violations('sit_controller.processes', 'import numpy as np\n', RULES)
    assert not violations('sit_controller.ros.controller_node', 'from sit_controller.ros.loop import rt\n', RULES)


def test_every_folder_of_ros_has_a_rule_of_its_own():
    folders = sorted(p.parent.name for p in (ROOT / 'sit_controller' / 'ros').glob('*/__init__.py'))
    subjects = {subject for names, _ in RULES for subject in names}
    assert folders and [f for f in folders if f'sit_controller.ros.{f}' not in subjects] == []


def private_imports(path: Path) -> list[str]:
    """`from project.module import _name` (a name another module keeps to itself)."""
    found = []
    for line, imported, names in imports(ast.parse(path.read_text()), '', False):
        if not (any(within(imported, p) for p in PACKAGES) or imported in ('ros_helpers', 'strategies')):
            continue                                          # third-party internals are not ours to judge
        private = [part for part in imported.split('.') + names if part.startswith('_') and not part.startswith('__')]
        found += [f'{path.relative_to(ROOT)}:{line} {imported} {names}'] if private else []
    return found


def test_no_module_imports_another_modules_private_names():
    files = list(MODULES.values()) + sorted((ROOT / 'test').rglob('*.py'))
    assert [hit for path in files for hit in private_imports(path)] == []


def test_the_ros_tests_live_apart_from_the_pure_ones():
    """test/ros/ itself holds the tests that start a ROS process or context (marked ros); its folders,
    one per folder of sit_controller/ros/, the pure ones."""
    ros_folder = ROOT / 'test' / 'ros'
    marked = {p.name: 'pytest.mark.ros' in p.read_text() for p in ros_folder.rglob('test_*.py')}
    at_top = {p.name for p in ros_folder.glob('test_*.py')}
    assert [name for name in at_top if not marked[name]] == []
    assert [name for name, ros in marked.items() if ros and name not in at_top] == []
    folders = {p.name for p in ros_folder.iterdir() if p.is_dir() and p.name != '__pycache__'}
    assert folders <= {p.parent.name for p in (ROOT / 'sit_controller' / 'ros').glob('*/__init__.py')}
