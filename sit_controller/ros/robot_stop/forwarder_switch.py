"""The robot's stop and start from a node outside the controller manager: the forwarder deactivated or
activated through `<controller_manager>/switch_controller` (controller_manager_msgs/srv/SwitchController).
Deactivated, franka_ros2 stops the robot and its joint controllers hold the arm (the bridge does the same);
activated, torque control starts again from zero. A stop asks BEST_EFFORT: its aim is the forwarder
inactive, so one already inactive (another node stopped the robot) answers ok, with the manager's "no
controllers need to be activated or deactivated", where STRICT refuses it; a name the manager does not
know is refused either way. A start asks STRICT (an active forwarder refuses it, and says so). A zero
command instead floats the arm in the robot's gravity compensation, and a payload the robot does not
know falls.

Non-blocking, for a node's loop: `request()` sends, `outcome(now_ns)` reads the answer once it has come
or switch_timeout_s has passed (the client's responses are taken by the node's executor thread).
"""
from __future__ import annotations

from typing import NamedTuple

from controller_manager_msgs.srv import SwitchController


class SwitchOutcome(NamedTuple):
    """The controller manager's answer: ok, whether it answered at all, and its message (or why none)."""
    ok: bool
    answered: bool
    message: str

    @property
    def already(self) -> str:
        """' (already so: <the manager's message>)' for an ok with nothing switched, else ''."""
        return f' (already so: {self.message})' if self.ok and self.message else ''


class ForwarderSwitch:
    """One switch_controller client for the forwarder `controller_name`; one request at a time."""

    def __init__(self, node, controller_manager: str, controller_name: str, timeout_s: float):
        self.service = controller_manager.rstrip('/') + '/switch_controller'
        self.controller_name = controller_name
        self.timeout_ns = round(timeout_s * 1e9)
        self.client = node.create_client(SwitchController, self.service)
        self.activating = False            # what the pending request asks (meaningful while pending)
        self.deadline_ns: int | None = None   # set while a request is pending: its answer is due by then
        self._future = None

    @property
    def pending(self) -> bool:
        """A request was sent and its outcome not yet read."""
        return self._future is not None

    def ready(self) -> bool:
        """A controller manager answers at the service (as discovered)."""
        return self.client.service_is_ready()

    def request(self, activate: bool, now_ns: int, on_answer=None) -> bool:
        """Ask to activate (True) or deactivate (False) the forwarder; on_answer() is called (in the executor
        thread) when the answer comes. False, and nothing sent, if no manager answers or one is pending."""
        if self.pending or not self.ready():
            return False
        names = [self.controller_name]
        request = SwitchController.Request(activate_controllers=names if activate else [],
                                           deactivate_controllers=[] if activate else names,
                                           strictness=SwitchController.Request.STRICT if activate
                                           else SwitchController.Request.BEST_EFFORT)
        self._future = self.client.call_async(request)
        if on_answer is not None:
            self._future.add_done_callback(lambda _: on_answer())
        self.activating, self.deadline_ns = activate, now_ns + self.timeout_ns
        return True

    def outcome(self, now_ns: int) -> SwitchOutcome | None:
        """The pending request's outcome once answered or past its deadline (then no longer pending); None
        while it is due, or if none is pending."""
        future = self._future
        if future is None or (not future.done() and now_ns < self.deadline_ns):
            return None
        self._future = self.deadline_ns = None
        if not future.done():
            self.client.remove_pending_request(future)
            return SwitchOutcome(False, False,
                                 f"'{self.service}' did not answer within {self.timeout_ns * 1e-6:.0f} ms")
        response = future.result()
        if response is None:
            return SwitchOutcome(False, False, f"'{self.service}' gave no response")
        return SwitchOutcome(bool(response.ok), True, response.message)
