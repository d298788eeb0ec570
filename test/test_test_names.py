"""One behaviour per test, and its name says it (CONTRIBUTING.md): fewer than MAX_AND_FRACTION of the
suite's test functions have `_and_` in their names, the mark of a test that checks two behaviours."""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_AND_FRACTION = 0.10      # the share of `_and_` names stays below this


def defined_test_names(source: str) -> list[str]:
    """The names of the test functions (test_*) defined in source, methods included."""
    return [node.name for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name.startswith('test_')]


def and_fraction(names: list[str]) -> float:
    """The share of names with `_and_` in them (0 for none)."""
    return sum('_and_' in name for name in names) / len(names) if names else 0.0


def test_fewer_than_a_tenth_of_the_test_names_join_two_behaviours():
    files = sorted((ROOT / 'test').rglob('test_*.py'))
    names = [name for path in files for name in defined_test_names(path.read_text())]
    joined = sorted(name for name in names if '_and_' in name)
    assert and_fraction(names) < MAX_AND_FRACTION, joined


def test_the_count_takes_test_methods_too_but_no_helper():
    source = ('def test_a_and_b():\n    pass\n\ndef helper_and_more():\n    pass\n\n'
              'class TestX:\n    def test_c(self):\n        pass\n')
    assert defined_test_names(source) == ['test_a_and_b', 'test_c']
    assert and_fraction(defined_test_names(source)) == 0.5
