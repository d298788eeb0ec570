"""The size limits of the production code: every file of the folders in LIMITED is under MAX_FILE_LINES
lines, and no function or method in them is over MAX_FUNCTION_LINES lines (from its `def` to its last
line, docstring included), so that each file is one concept a reader takes in at once."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LIMITED = ('sit_controller/core', 'sit_controller/ros', 'sim_bridge')
MAX_FILE_LINES = 300          # a file has fewer lines than this
MAX_FUNCTION_LINES = 60       # a function has at most this many
FILES = sorted(p for folder in LIMITED for p in (ROOT / folder).rglob('*.py'))


def long_functions(source: str) -> list[str]:
    """'name:line (n lines)' of each function or method of source over MAX_FUNCTION_LINES lines."""
    return [f'{node.name}:{node.lineno} ({node.end_lineno - node.lineno + 1} lines)'
            for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]


def test_the_limited_folders_hold_files():
    assert {str(p.parent.relative_to(ROOT)) for p in FILES} >= set(LIMITED)


@pytest.mark.parametrize('path', FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_file_is_under_the_line_limit(path):
    assert len(path.read_text().splitlines()) < MAX_FILE_LINES


@pytest.mark.parametrize('path', FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_is_over_the_line_limit(path):
    assert long_functions(path.read_text()) == []


def test_the_check_catches_only_the_long_method():
    body = ''.join(f'        x{i} = {i}\n' for i in range(MAX_FUNCTION_LINES - 1))
    source = f'class A:\n    def long(self):\n{body}        return x0\n\n    def short(self):\n        return 1\n'
    assert long_functions(source) == [f'long:2 ({MAX_FUNCTION_LINES + 1} lines)']
