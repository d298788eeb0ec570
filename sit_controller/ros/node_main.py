"""The main() of every node of the package (controller, command guard, bridge): `run_node`."""
from __future__ import annotations

import signal
import sys
from collections.abc import Callable

from sit_controller.core.param_spec import ConfigError
from sit_controller.ros.parameters import arguments


def install_stop_handlers(request_stop: Callable[[], None]) -> None:
    """SIGINT and SIGTERM call request_stop() (the node's loop then commands zero and exits cleanly)."""
    def on_signal(signum, frame):
        request_stop()
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)


def _refuse(node_name: str, problem: str) -> int:
    print(f'[FATAL] [{node_name}]: refusing to start: {problem}', file=sys.stderr, flush=True)
    return 2


def run_node(node_name: str, node_factory: Callable, args: list[str] | None = None) -> int:
    """rclpy.init (a --params-file rcl cannot read, or one with no section for the node, is refused,
    naming the file), the node (a ConfigError is refused: 'refusing to start: <field, value, allowed>',
    exit 2, nothing commanded), SIGINT/SIGTERM -> node.request_stop(), node.run() (which ends in the
    node's own safe stop), destroy, shutdown. Returns the exit code."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    argv = list(sys.argv if args is None else args)
    try:        # files that would start the node on its defaults without a word, refused before rcl reads them
        arguments.check_parameter_files(argv, node_name)
    except ConfigError as err:
        return _refuse(node_name, arguments.refusal_line(err))
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as err:  # noqa: BLE001  (rclpy's RCLError, not public: e.g. a --params-file that is not YAML)
        return _refuse(node_name, arguments.unreadable_file_problem(argv) or str(err))
    try:
        try:
            node = node_factory()
        except ConfigError as err:
            rclpy.logging.get_logger(node_name).fatal(f'refusing to start: {err}')
            return 2
        install_stop_handlers(node.request_stop)
        node.run()
        node.destroy_node()
        return 0
    finally:
        if rclpy.ok():
            rclpy.shutdown()
