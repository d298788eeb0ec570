"""The kernels' cache is keyed by every kernel source: editing a callee (constraints) must not leave a
caller (law.sit_tick, which numba inlines it into) compiled from the old code."""
from sit_controller.core import jit


def test_cache_directory_changes_with_any_kernel_source(tmp_path, monkeypatch):
    sources = [tmp_path / 'law.py', tmp_path / 'constraints.py']
    for path in sources:
        path.write_text('def f():\n    return 1\n')
    monkeypatch.setattr(jit, 'KERNEL_SOURCES', tuple(sources))
    monkeypatch.setenv('SIT_NUMBA_CACHE_DIR', str(tmp_path / 'cache'))
    before = jit.cache_dir()
    assert before == jit.cache_dir() and before.parent == tmp_path / 'cache'
    sources[1].write_text('def f():\n    return 2\n')            # only the callee's file changes
    assert jit.cache_dir() != before


def test_every_module_with_a_kernel_is_in_the_key():
    import ast
    from pathlib import Path
    package = Path(jit.__file__).resolve().parents[1]
    with_kernels = {path for path in package.rglob('*.py')
                    if any(isinstance(node, ast.FunctionDef) and any(
                        getattr(d, 'id', None) == 'kernel' for d in node.decorator_list)
                        for node in ast.walk(ast.parse(path.read_text())))
                    or 'kernel(' in path.read_text() and path.name != 'jit.py'}
    assert with_kernels <= set(jit.KERNEL_SOURCES)
