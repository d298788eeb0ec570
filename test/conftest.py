"""Session set-up: the core's compiled kernels are loaded (or compiled) once before any test, so that
no node started by a test compiles them on its first tick (`make` has usually done it already)."""
from sit_controller.core.warmup import warm_up


def pytest_sessionstart(session):
    warm_up()
