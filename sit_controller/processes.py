"""Node processes and their ROS domain: the one launcher and the one domain-id policy of
`sit-experiment --transport ros`, sit-bench, the soak and the tests (no rclpy import).

`NodeGroup` starts the nodes of one run (the controller and the bridge: sit_controller.cell describes
them; the bench's probes, a relay) in order, each a NodeProcess with its log `<log_dir>/<stem><name>.log`,
says which one has exited while the run waits (`exited`), and stops or kills them all.

Domain ids (ROS_DOMAIN_ID) by purpose, so that runs side by side on one machine never share a domain:

    purpose      ids      override
    test         1..49    $SIT_TEST_DOMAIN_RANGE=FIRST:COUNT (one id per test: pid and a counter)
    experiment   50..79   $SIT_ROS_DOMAIN_ID (one id for the whole run)
    bench        80..89   $SIT_ROS_DOMAIN_ID
    soak         90..99   $SIT_ROS_DOMAIN_ID

Every process started here runs with localhost-only discovery (ROS_AUTOMATIC_DISCOVERY_RANGE=
LOCALHOST; the deprecated ROS_LOCALHOST_ONLY removed) in its own process group, its output in a
log file; `stop()` is SIGINT then SIGKILL of the group, `kill()` SIGKILL of the group.
$SIT_ROS_DISCOVERY_RANGE replaces LOCALHOST (with SUBNET a Fast DDS profile in
$FASTRTPS_DEFAULT_PROFILES_FILE decides transports and reach: rmw's LOCALHOST overrides the
profile's transports; the test session does so, test/fastdds_udp_loopback.xml).
"""
from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Protocol

DOMAIN_ENV = 'SIT_ROS_DOMAIN_ID'
DISCOVERY_ENV = 'SIT_ROS_DISCOVERY_RANGE'
DISCOVERY_RANGES = ('LOCALHOST', 'SUBNET', 'OFF', 'SYSTEM_DEFAULT')     # rmw's names
TEST_RANGE_ENV = 'SIT_TEST_DOMAIN_RANGE'
DOMAIN_RANGES: dict[str, tuple[int, int]] = {      # purpose -> (first id, count)
    'test': (1, 49), 'experiment': (50, 30), 'bench': (80, 10), 'soak': (90, 10)}
MAX_DOMAIN_ID = 232       # the highest id whose DDS ports fit in 16 bits (7400 + 250 id + ...)
_test_ids = itertools.count()


class DomainIdError(ValueError):
    """An environment override of the domain id that is not a usable ROS_DOMAIN_ID."""


def _parse_id(variable: str, text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise DomainIdError(f'{variable}={text!r}: allowed an integer ROS_DOMAIN_ID in 0..{MAX_DOMAIN_ID}')
    return value


def domain_range(purpose: str) -> tuple[int, int]:
    """(first id, count) of a purpose's range; $SIT_TEST_DOMAIN_RANGE=FIRST:COUNT moves the test range."""
    if purpose not in DOMAIN_RANGES:
        raise ValueError(f'domain purpose {purpose!r}: allowed {", ".join(DOMAIN_RANGES)}')
    text = os.environ.get(TEST_RANGE_ENV) if purpose == 'test' else None
    if not text:
        return DOMAIN_RANGES[purpose]
    first_text, _, count_text = text.partition(':')
    try:
        first, count = int(first_text), int(count_text)
    except ValueError:
        first = count = -1
    if first < 0 or count < 1 or first + count - 1 > MAX_DOMAIN_ID:
        raise DomainIdError(f'{TEST_RANGE_ENV}={text!r}: allowed FIRST:COUNT with 0 <= FIRST and '
                            f'FIRST + COUNT - 1 <= {MAX_DOMAIN_ID}, e.g. 120:20')
    return first, count


def domain_id(purpose: str) -> int:
    """The ROS_DOMAIN_ID for a run of this purpose (module docstring): for experiment, bench and soak
    $SIT_ROS_DOMAIN_ID if set, else one id of the range chosen by the pid; for tests a new id of the
    test range on every call (pid and a counter: consecutive tests of one session differ)."""
    if purpose != 'test' and os.environ.get(DOMAIN_ENV):
        return _parse_id(DOMAIN_ENV, os.environ[DOMAIN_ENV])
    first, count = domain_range(purpose)
    salt = next(_test_ids) if purpose == 'test' else 0
    return first + (os.getpid() * 7 + salt) % count


def discovery_range(env: Mapping[str, str] | None = None) -> str:
    """LOCALHOST, or $SIT_ROS_DISCOVERY_RANGE (one of DISCOVERY_RANGES) if set."""
    text = (os.environ if env is None else env).get(DISCOVERY_ENV) or 'LOCALHOST'
    if text not in DISCOVERY_RANGES:
        raise ValueError(f'{DISCOVERY_ENV}={text!r}: allowed {", ".join(DISCOVERY_RANGES)}')
    return text


def ros_environment(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a node process: `base` (default os.environ) with its domain, the discovery
    range (discovery_range: localhost only by default) and unbuffered output (its log is complete up
    to the moment it dies)."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(int(domain_id))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery_range(env)
    env.pop('ROS_LOCALHOST_ONLY', None)       # deprecated in Jazzy; the range above replaces it
    env['PYTHONUNBUFFERED'] = '1'
    return env


def use_discovery_range() -> None:
    """This process's own participants (a probe, a telemetry subscriber) discover as the nodes it
    starts do (discovery_range); their domain is given to rclpy.init(domain_id=...)."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery_range()
    os.environ.pop('ROS_LOCALHOST_ONLY', None)


def node_argv(module: str, ros_args: Sequence[str] = (), prefix: Sequence[str] = ()) -> list[str]:
    """`[prefix...] python -m module --ros-args ros_args...` with this interpreter (prefix: e.g. chrt)."""
    return [*prefix, sys.executable, '-m', module, '--ros-args', *ros_args]


class NodeProcess:
    """A node subprocess in its own process group (session), stdout and stderr in `log_path`.

    argv: the command (see node_argv); env: its environment (see ros_environment). The caller owns
    the clean-up: `stop()` or `kill()` (both close the log; either may be called more than once).
    """

    def __init__(self, name: str, argv: Sequence[str], env: Mapping[str, str], log_path: Path):
        self.name = name
        self.log_path = Path(log_path)
        self._log = self.log_path.open('w')
        try:
            self.proc = subprocess.Popen(list(argv), env=dict(env), stdout=self._log, stderr=subprocess.STDOUT,
                                         start_new_session=True)
        except OSError:
            self._log.close()
            raise

    @property
    def pid(self) -> int:
        """The node process's id."""
        return self.proc.pid

    @property
    def returncode(self) -> int | None:
        """The exit status, None while it runs (as of the last poll)."""
        return self.proc.returncode

    def alive(self) -> bool:
        """Whether the process still runs."""
        return self.proc.poll() is None

    def signal(self, signum: int) -> None:
        """Send signum to the node (not its group: the node's own handler decides)."""
        if self.alive():
            self.proc.send_signal(signum)

    def wait(self, timeout_s: float = 20.0) -> int:
        """Its exit code; subprocess.TimeoutExpired if it is still running after timeout_s."""
        return self.proc.wait(timeout_s)

    def log(self) -> str:
        """Everything it has written so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def tail(self, lines: int = 15) -> str:
        """Its last `lines` lines of output (for an error message)."""
        return '\n'.join(self.log().splitlines()[-lines:])

    def kill(self) -> int:
        """SIGKILL to its whole process group now (if it runs); returns the exit code."""
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
        self._log.close()
        return self.proc.returncode

    def stop(self, timeout_s: float = 10.0) -> int:
        """SIGINT (the node's safe stop), then kill() if it has not exited after timeout_s; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                pass
        return self.kill()


class DescribedNode(Protocol):
    """What NodeGroup.start needs of a node's description (sit_controller.cell.CellNode)."""

    module: str

    def ros_args(self) -> list[str]:
        """The command line after --ros-args."""

    def prefix(self) -> list[str]:
        """The command prefix (chrt) of its priority."""


def described_node_argv(node: DescribedNode, prefix: Sequence[str] | None = None) -> list[str]:
    """node_argv of a described node, under `prefix` (default the node's own: its fifo_priority's chrt)."""
    return node_argv(node.module, node.ros_args(), node.prefix() if prefix is None else prefix)


class NodeGroup:
    """The node processes of one run, by name in start order; the caller owns the clean-up (stop() or
    kill(), both idempotent)."""

    def __init__(self, env: Mapping[str, str], log_dir: Path, log_stem: str = ''):
        """env: every node's environment (ros_environment); their logs log_dir/<log_stem><name>.log."""
        self.env, self.log_dir, self.log_stem = dict(env), Path(log_dir), log_stem
        self.nodes: dict[str, NodeProcess] = {}

    def launch(self, name: str, argv: Sequence[str]) -> NodeProcess:
        """Start argv as the group's node `name` (ValueError if the group has one of that name: its log)."""
        if name in self.nodes:
            raise ValueError(f'node {name!r} started twice in one group (its log {self.log_stem}{name}.log)')
        process = NodeProcess(name, argv, self.env, self.log_dir / f'{self.log_stem}{name}.log')
        self.nodes[name] = process
        return process

    def start(self, name: str, node: DescribedNode, prefix: Sequence[str] | None = None) -> NodeProcess:
        """Start a described node (`python -m module --ros-args ...`) as `name`, under `prefix` (default the
        node's own, its fifo_priority's chrt)."""
        return self.launch(name, described_node_argv(node, prefix))

    def exited(self, what: str) -> str | None:
        """'<name> exited with <code> while <what>:' and its log's tail for the first node no longer running,
        None while all run."""
        for process in self.nodes.values():
            if not process.alive():
                return f'{process.name} exited with {process.returncode} while {what}:\n{process.tail()}'
        return None

    def stop(self, timeout_s: float = 10.0, reverse: bool = False) -> dict[str, int]:
        """stop() each node (SIGINT, then SIGKILL after timeout_s) in start order (reverse: the last first);
        {name: exit code}."""
        order = reversed(self.nodes.values()) if reverse else self.nodes.values()
        return {process.name: process.stop(timeout_s) for process in order}

    def kill(self) -> None:
        """SIGKILL every node's process group (those still running)."""
        for process in self.nodes.values():
            process.kill()
