"""ros.command_guard: the CommandGuard node in process, its commands fed and its topic read directly (its rules
without ROS: robot_stop/test_guard.py; the guard on the running stack: test_safety_guard.py)."""
import numpy as np
import pytest
from controller_manager_msgs.srv import SwitchController

from ros_helpers import ZERO, wait_for

pytestmark = pytest.mark.ros          # an rclpy context in this process (make test-fast skips)


def test_guard_repeats_its_zero_until_a_controller_command_not_its_own_echo(ros_domain):
    """A safety stop is not a single sample: after the timeout the guard publishes zero ZERO_REPEATS
    times, command_timeout_s apart (its own zero, echoed back, does not end the repeats); a non-zero
    command from a controller that comes back ends them and starts the watch again. No controller
    manager answers here: this is the zero fallback."""
    import rclpy
    from rclpy.context import Context

    from sit_controller.ros.command_guard import CommandGuard
    from sit_controller.ros.loop import cdr
    from sit_controller.ros.robot_stop.guard import ZERO_REPEATS
    domain_id, _, _ = ros_domain
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        guard = CommandGuard(context=context)
        published = []
        guard.publisher.publish = published.append          # what the forwarder would receive
        command = cdr.Float64ArrayEncoder(len(ZERO))
        np.copyto(command.data, 0.5)
        zeros = lambda: [cdr.float64_array_data(raw).tolist() for raw in published]
        timeout_ns, t_ns = guard.timeout_ns, 1_000_000_000
        guard.on_command(command.to_bytes(), t_ns)
        guard.check(t_ns + timeout_ns // 2)
        assert published == []                              # within the timeout: nothing
        for _ in range(ZERO_REPEATS + 2):
            t_ns += timeout_ns
            guard.check(t_ns)
            if published and len(published) <= ZERO_REPEATS:
                guard.on_command(published[-1], t_ns)        # the echo of its own zero
        assert zeros() == [ZERO] * ZERO_REPEATS and guard.rules.deadline_ns is None
        counts = guard.rules.counts
        assert counts['zeros_commanded'] == 1 and counts['controller_stops'] == 0   # no manager here
        # a controller back mid-way: its command ends the repeats and re-arms the watch
        published.clear()
        guard.on_command(command.to_bytes(), t_ns)
        guard.check(t_ns + timeout_ns)
        guard.on_command(command.to_bytes(), t_ns + timeout_ns + 1)
        rules = guard.rules
        assert len(published) == 1 and rules.zeros_due == 0 and rules.deadline_ns == t_ns + 2 * timeout_ns + 1
        guard.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.parametrize('manager_ok', [True, False], ids=['switched', 'refused'])
def test_guard_commands_zero_only_when_switch_controller_refuses_its_stop(ros_domain, manager_ok):
    """Past the timeout the guard asks the controller manager to deactivate the forwarder (BEST_EFFORT) and
    publishes nothing; a refusal (here: ok false) makes it command zero instead."""
    import rclpy
    from rclpy.context import Context

    from sit_controller.ros.command_guard import CommandGuard
    from sit_controller.ros.loop import cdr
    from sit_controller.ros.loop.rt import ExecutorThread
    from sit_controller.ros.robot_stop.guard import ZERO_REPEATS
    domain_id, _, probe = ros_domain
    requests = []

    def switch(request, response):
        requests.append((list(request.deactivate_controllers), list(request.activate_controllers),
                         request.strictness))
        response.ok, response.message = manager_ok, '' if manager_ok else 'refused by the test'
        return response

    probe.node.create_service(SwitchController, '/controller_manager/switch_controller', switch)
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        guard = CommandGuard(context=context)
        spinner = ExecutorThread(guard, period_s=0.01, background=False).start()   # the client's responses
        published = []
        guard.publisher.publish = published.append
        assert wait_for(guard.switch.ready)
        command = cdr.Float64ArrayEncoder(len(ZERO))
        np.copyto(command.data, 0.5)
        t_ns = 1_000_000_000
        guard.on_command(command.to_bytes(), t_ns)
        guard.check(t_ns + guard.timeout_ns)
        assert guard.switch.pending and published == []
        assert wait_for(lambda: (guard.check(t_ns + guard.timeout_ns + 1), not guard.switch.pending)[1])
        assert requests == [(['effort_controller'], [], SwitchController.Request.BEST_EFFORT)]
        if manager_ok:
            assert guard.rules.counts['controller_stops'] == 1 and guard.rules.counts['zeros_commanded'] == 0
            assert published == [] and guard.rules.deadline_ns is None
        else:
            assert guard.rules.counts['controller_stops'] == 0 and guard.rules.counts['zeros_commanded'] == 1
            assert [cdr.float64_array_data(raw).tolist() for raw in published] == [ZERO]
            assert guard.rules.zeros_due == ZERO_REPEATS - 1
        spinner.stop()
        guard.destroy_node()
    finally:
        rclpy.shutdown(context=context)
