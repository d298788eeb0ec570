"""The controller's reception time of a state is on the node clock it started with: wall time, or
under use_sim_time the state's own stamp while no /clock has come (the later of the two). The node
reads whether ROS time is active once (use_sim_time has no live change), not per state."""
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from sit_controller.ros import controller_node

from ros_helpers import CONTROLLER_PARAMS, next_domain_id

pytestmark = pytest.mark.ros          # starts rclpy contexts (make test-fast skips)
STAMP_S = 123.0                       # a sim-time stamp, far from wall time; no /clock is published


@pytest.mark.parametrize('sim_time', [False, True])
def test_reception_time_is_on_the_clock_the_node_started_with(sim_time):
    context = Context()
    rclpy.init(context=context, domain_id=next_domain_id(),
               args=['--ros-args', '--params-file', str(CONTROLLER_PARAMS), '-p', f'use_sim_time:={sim_time}'])
    node = controller_node.ControllerNode(context=context)
    try:
        if sim_time:
            assert node._rx_now_ns(STAMP_S) == int(STAMP_S * 1e9)      # ROS time 0 (no /clock yet): the stamp
        else:
            assert abs(node._rx_now_ns(STAMP_S) - time.time_ns()) < 5e9
        refused = node.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, not sim_time)])[0]
        assert not refused.successful and 'use_sim_time' in refused.reason     # so the clock stays the same
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
