"""The logging-overhead benchmark (sit-bench's logging_* figures) without a ROS graph: every call of
its ticks is written, none dropped, and its percentiles are ordered (no timing asserted)."""
from sit_controller.bench.logging_overhead import measure_logging_overhead


def test_the_logging_overhead_is_measured_over_every_message_written():
    figures = measure_logging_overhead(200)
    assert figures['dropped'] == 0 and figures['messages_written'] == 600
    assert 0.0 < figures['median_us'] <= figures['p99_us'] <= figures['max_us']
