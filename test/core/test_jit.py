"""The kernels' cache is keyed by every kernel source: editing a callee (constraints) must not leave a
caller (law_tick.sit_tick, which numba inlines it into) compiled from the old code."""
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


def test_a_filtered_controller_ticks_on_its_one_compiled_entry_as_the_dispatcher_does():
    """With the measurement filter on (the joint-space file), the controller's tick is its one compiled
    entry of law_table.law_tick_on_table (joint_sit_tick, the filter inside: no per-call dispatch);
    its commands and filtered state equal those of the dispatcher called on the same table."""
    import numpy as np

    from sit_controller.core import law, law_table
    from sit_controller.core.config import ControllerConfig
    from sit_controller.core.params_file import read_node_parameters
    from sit_controller.core.warmup import CONFIG_DIR
    config = ControllerConfig.from_parameters(read_node_parameters(CONFIG_DIR / 'controller_joint_space.yaml'))
    assert config.parameters['filter.cutoff_hz'] > 0.0
    entry, dispatched = law.SitController(config), law.SitController(config)
    assert entry._tick is not law_table.law_tick_on_table
    dispatched._tick = law_table.law_tick_on_table          # numba's type-checking dispatcher
    rng = np.random.default_rng(3)
    state = np.zeros((2, 7))
    q, dq = state
    q[:] = config.limits.q_min_rad * 0.3 + config.limits.q_max_rad * 0.7
    entry.arm(0.0, q, dq)
    dispatched.arm(0.0, q, dq)
    for k in range(1, 200):
        q += 0.001 * dq
        dq += rng.normal(scale=0.05, size=7)
        assert np.array_equal(entry.step(0.001 * k, q, dq), dispatched.step(0.001 * k, q, dq))
        assert np.array_equal(entry.state_filtered, dispatched.state_filtered)
    assert np.any(entry.u != 0.0)
