"""The controller node's life cycle (sit_controller.ros.decisions.supervisor) without ROS: every state and
transition, the operations each event returns, the counters and the diagnostics level."""
from collections import Counter

import pytest

from sit_controller.ros.decisions import supervisor as sv
from sit_controller.ros.decisions.state_verdicts import Action
from sit_controller.ros.decisions.supervisor import Mode, Operation

TIMEOUT_S = 0.02
MS = 1_000_000                      # ns


class Log(list):
    """A logger that keeps (level, line)."""

    def warning(self, line):
        self.append(('warn', line))

    def error(self, line):
        self.append(('error', line))


def make(step_on_state=True):
    log = Log()
    return sv.Supervisor(TIMEOUT_S, log, Counter(), step_on_state=step_on_state), log


def armed(t_ns=1000 * MS):
    s, log = make()
    assert s.state(Action.STEP, None, '', t_ns) == (Operation.ARM, Operation.STEP)
    s.arm_done(1.0)
    return s, log


def test_waiting_answers_an_ignored_state_with_zero():
    s, _ = make()
    assert s.mode == Mode.WAITING and not s.armed and s.status()[0] == 'WARN'
    assert s.state(Action.IGNORE, 'non_finite', 'x', 5 * MS) == (Operation.ZERO,)
    assert s.rx_ns is None and s.age_s(5 * MS) == float('inf')  # an ignored state is not fresh
    assert s.tick() == (Operation.ZERO,)                                # timer mode, nothing held


def test_waiting_arms_on_the_first_valid_state_then_holds_over_ignored_ones():
    s, _ = make()
    assert s.state(Action.IGNORE, 'non_finite', 'x', 5 * MS) == (Operation.ZERO,)
    assert s.state(Action.STEP, None, '', 7 * MS) == (Operation.ARM, Operation.STEP)
    s.arm_done(0.007)
    assert s.armed and s.status() == ('OK', 'armed')
    assert s.state(Action.STEP, None, '', 8 * MS) == (Operation.STEP,)
    assert s.state(Action.IGNORE, 'missing_joints', 'x', 9 * MS) == ()  # armed: the last command is held
    assert s.rx_ns == 8 * MS


def test_timer_mode_steps_on_the_tick_not_on_the_state():
    s, _ = make(step_on_state=False)
    assert s.state(Action.STEP, None, '', MS) == ()
    assert s.tick() == (Operation.ARM, Operation.STEP)
    s.arm_done(0.001)
    assert s.tick() == (Operation.STEP,) and s.state(Action.STEP, None, '', 2 * MS) == ()
    assert s.state(Action.RESTART, 'stamp_jump', 'gap', 900 * MS) == (Operation.DISARM,)
    assert s.mode == Mode.WAITING and s.tick() == (Operation.ARM, Operation.STEP)


def test_a_refused_arming_commands_zero_until_the_next_state():
    s, _ = make()
    assert s.state(Action.STEP, None, '', MS) == (Operation.ARM, Operation.STEP)
    assert s.arm_failed() == (Operation.DISARM,)
    assert s.mode == Mode.WAITING and not s.held and s.counts['arm_failures'] == 1
    assert s.tick() == (Operation.ZERO,)
    assert s.state(Action.STEP, None, '', 2 * MS) == (Operation.ARM, Operation.STEP)


def test_stale_disarms_forgets_the_stamp_reports_error_then_rearms_counted():
    s, log = armed(1000 * MS)
    assert s.timeout(1000 * MS + 20 * MS) == ()                  # exactly the limit: still fresh
    assert s.timeout(1000 * MS + 21 * MS) == (Operation.DISARM, Operation.FORGET)
    assert s.mode == Mode.STALE and s.counts['stale_events'] == 1 and log[-1][0] == 'error'
    assert 'state stale' in log[-1][1] and s.status() == ('ERROR', 'state stale: zero torque, disarmed')
    assert s.timeout(2000 * MS) == ()                            # once per gap
    assert s.state(Action.IGNORE, 'non_finite', 'x', 2000 * MS) == (Operation.ZERO,)
    assert s.status()[0] == 'ERROR'                              # until re-armed
    assert s.state(Action.STEP, None, '', 2001 * MS) == (Operation.ARM, Operation.STEP)
    s.arm_done(2.001)
    assert s.armed and s.counts['rearms_after_stale'] == 1 and 'fresh states again' in log[-1][1]
    assert s.counts['stale_events'] == 1


def test_no_stale_check_before_the_first_state():
    s, _ = make()
    assert s.timeout(10_000 * MS) == () and s.mode == Mode.WAITING


def test_a_first_state_at_time_zero_is_fresh():
    s, _ = make()
    # sim time: the first state at t = 0
    assert s.state(Action.STEP, None, '', 0) == (Operation.ARM, Operation.STEP)
    s.arm_done(0.0)
    assert s.age_s(0) == 0.0 and s.timeout(20 * MS) == () and s.armed


def test_stamp_jump_while_armed_zero_then_rearm_from_that_state():
    s, _ = armed()
    assert s.state(Action.RESTART, 'stamp_jump', 'gap', 1100 * MS) == (Operation.DISARM, Operation.ARM, Operation.STEP)
    assert s.mode == Mode.WAITING
    s.arm_done(1.1)
    assert s.armed and s.counts['rearms_after_stale'] == 0       # a gap, not a stale event


def test_unsafe_state_latches_a_fault_answered_with_zero_until_rearm():
    s, log = armed()
    # zero, and the robot stopped (the arm held: a payload it does not know does not fall)
    assert s.state(Action.FAULT, 'position_outside_limits', 'joint 4 at -0.05', 1001 * MS) == \
        (Operation.DISARM, Operation.STOP)
    assert s.mode == Mode.FAULTED and list(s.faults) == ['position_outside_limits']
    level, message = s.status()
    assert level == 'ERROR' and 'zero torque until ~/rearm' in message and 'joint 4' in message
    assert s.state(Action.ZERO, 'fault_latched', '', 1002 * MS) == (Operation.DISARM,)     # safe states: zero
    assert s.state(Action.IGNORE, 'non_finite', '', 1003 * MS) == (Operation.ZERO,)
    assert s.tick() == (Operation.ZERO,) and s.timeout(5000 * MS) == ()              # no stale while faulted
    # refused: no fresh state; the state judgement still outside; then cleared
    operations, why = s.rearm(1002 * MS + 21 * MS, lambda: None)
    assert operations == () and 'no fresh state' in why and s.mode == Mode.FAULTED
    operations, why = s.rearm(1002 * MS + 5 * MS, lambda: 'still outside the safe set: q4')
    assert operations == () and 'still outside' in why and 'position_outside_limits' in why
    operations, why = s.rearm(1002 * MS + 5 * MS, lambda: None)
    assert operations == (Operation.START,) and why == ''          # the robot started first
    assert s.counts['faults_cleared'] == 1 and 'cleared by ~/rearm' in log[-1][1] and not s.faults
    assert s.started() == (Operation.ARM,)                         # its answer: armed on the held state
    s.arm_done(1.002)
    assert s.armed and s.counts['rearms_service'] == 1


def test_rearm_clears_every_latched_fault_in_one_call():
    s, _ = armed()
    assert s.state(Action.FAULT, 'position_outside_limits', 'a', 1001 * MS) == (Operation.DISARM, Operation.STOP)
    assert s.state(Action.FAULT, 'velocity_absurd', 'b', 1002 * MS) == (Operation.DISARM,)   # stopped once
    assert s.exception('ValueError: boom') == (Operation.DISARM,)
    assert list(s.faults) == ['position_outside_limits', 'velocity_absurd', sv.TICK_EXCEPTION]
    assert '+ velocity_absurd, tick_exception' in s.status()[1]
    s.state(Action.ZERO, 'fault_latched', '', 1003 * MS)
    operations, _ = s.rearm(1004 * MS, lambda: None)
    assert operations == (Operation.START,) and not s.faults and s.counts['faults_cleared'] == 3


def test_exception_latches_the_supervisors_own_fault_states_answered_with_zero():
    s, _ = armed()
    assert s.exception('struct.error: unpack requires a buffer of 4 bytes') == (Operation.DISARM, Operation.STOP)
    assert s.mode == Mode.FAULTED and s.counts['tick_exceptions'] == 1
    assert s.state(Action.STEP, None, '', 1001 * MS) == (Operation.DISARM,)     # the judgement has no latch: still zero
    assert s.state(Action.RESTART, 'stamp_jump', '', 1500 * MS) == (Operation.DISARM,)
    operations, why = s.rearm(1500 * MS, lambda: 'still outside the safe set')
    assert operations == () and 'tick_exception not cleared' in why   # the judgement's latch has its say
    operations, why = s.rearm(1500 * MS, lambda: None)
    assert operations == (Operation.START,), why


def test_rearm_while_armed_or_waiting():
    s, _ = make()
    operations, why = s.rearm(0, lambda: None)
    assert operations == () and 'no fresh valid state' in why
    s, _ = armed()
    operations, why = s.rearm(1001 * MS, lambda: None)
    assert operations == (Operation.ARM, Operation.START) and why == ''   # re-armed without a limiter reset
    s.arm_done(1.001)
    assert s.armed and s.counts['rearms_service'] == 1
    s.timeout(2000 * MS)
    operations, why = s.rearm(2000 * MS, lambda: None)
    assert operations == () and 'no fresh valid state' in why and s.mode == Mode.STALE


def test_rearm_refused_by_the_law_leaves_it_disarmed():
    s, _ = armed()
    s.rearm(1001 * MS, lambda: None)
    assert s.arm_failed() == (Operation.DISARM,)
    assert s.mode == Mode.WAITING and not s.held and s.counts['rearms_service'] == 0


@pytest.mark.parametrize('action', list(Action))
def test_from_waiting_only_a_usable_state_arms(action):
    s, _ = make()
    operations = s.state(action, None if action == Action.STEP else 'a_reason', 'x', MS)
    assert operations and all(isinstance(op, Operation) for op in operations)
    assert (Operation.ARM in operations) == (action in (Action.STEP, Action.RESTART))


def test_a_persistent_breach_latches_arm_not_following_reported_at_once():
    s, log = armed()
    assert s.stepped(True, 1.000, 'x') == ()
    assert s.stepped(True, 1.019, 'x') == ()
    assert s.stepped(False, 1.020, 'x') == () and s.breach_since_s is None   # a run is unbroken ticks
    assert s.stepped(True, 1.021, 'x') == () and s.stepped(True, 1.030, 'x') == ()
    assert s.stepped(True, 1.041, '|zeta| = 1.2') == (Operation.DISARM, Operation.STOP, Operation.REPORT)  # 20 ms
    assert s.mode == Mode.FAULTED and list(s.faults) == [sv.NOT_FOLLOWING]
    assert s.counts['not_following_faults'] == 1 and 'SAFETY FAULT (arm_not_following)' in log[-1][1]
    assert s.status()[0] == 'ERROR' and '|zeta| = 1.2' in s.status()[1] and 't = 1.021 s' in s.status()[1]
    assert s.state(Action.STEP, None, '', 1042 * MS) == (Operation.DISARM,)    # zero until ~/rearm
    operations, _ = s.rearm(1042 * MS, lambda: None)
    assert operations == (Operation.START,) and s.started() == (Operation.ARM,)   # zero torque, present posture
    s.arm_done(1.042)
    assert s.breach_since_s is None and s.stepped(True, 1.043, 'x') == ()   # a new arming, a new run


def test_another_commander_disarms_the_law_reporting_an_error():
    s, _ = armed()
    assert s.commanders_seen('/other_controller') == (Operation.DISARM, Operation.REPORT)
    assert s.mode == Mode.WAITING and s.counts['foreign_commander_events'] == 1
    level, message = s.status()
    assert level == 'ERROR' and '/other_controller' in message
    assert s.commanders_seen('/other_controller') == ()          # once per appearance


def test_another_commander_blocks_arming_while_it_lasts():
    s, log = armed()
    s.commanders_seen('/other_controller')
    assert s.state(Action.STEP, None, '', 1001 * MS) == (Operation.ZERO,)
    assert s.commanders_seen('') == () and 'no other publisher' in log[-1][1]
    assert s.state(Action.STEP, None, '', 1002 * MS) == (Operation.ARM, Operation.STEP)


def test_another_commander_blocks_rearm_while_it_lasts():
    s, _ = armed()
    s.commanders_seen('/other_controller')
    operations, why = s.rearm(1001 * MS, lambda: None)
    assert operations == () and 'another publisher' in why


def test_a_commander_seen_while_not_armed_is_only_reported():
    s, _ = make()
    assert s.commanders_seen('/x') == (Operation.REPORT,)               # not armed: nothing to disarm
    assert s.state(Action.STEP, None, '', MS) == (Operation.ZERO,)


def _endpoint(namespace: str, name: str):
    """A publisher's graph entry as rclpy's get_publishers_info_by_topic gives it (namespace and name)."""
    from types import SimpleNamespace
    return SimpleNamespace(node_namespace=namespace, node_name=name)


def test_other_commanders_are_neither_this_node_nor_the_guard():
    """What the node's graph check feeds commanders_seen (ros.decisions.commanders): its own writer (once) and
    the guard's are not others; a namesake elsewhere, a second writer of its own name and, once counted, an
    unnamed writer are."""
    from sit_controller.ros.decisions.commanders import UNNAMED, other_commanders
    publishers = [_endpoint('/', 'sit_controller'), _endpoint('/', 'command_guard'), _endpoint('/', UNNAMED),
                  _endpoint('/left', 'sit_controller'), _endpoint('/', 'sit_controller')]
    assert other_commanders(publishers, '/sit_controller', 'command_guard', unnamed_counts=False) == \
        ['/left/sit_controller', '/sit_controller']                      # a namesake elsewhere still counts
    assert other_commanders(publishers, '/sit_controller', 'command_guard', unnamed_counts=True) == \
        ['/_NODE_NAME_UNKNOWN_', '/left/sit_controller', '/sit_controller']


def test_a_writer_not_yet_named_counts_only_after_its_grace():
    """An unnamed writer (the graph has not yet received its node's name) counts only once it has stayed
    unnamed for UNNAMED_GRACE_S over successive checks."""
    from sit_controller.ros.decisions.commanders import UNNAMED, UNNAMED_GRACE_S, CommanderWatch
    watch = CommanderWatch('/sit_controller', 'command_guard')
    mine = [_endpoint('/', 'sit_controller'), _endpoint('/', 'command_guard'), _endpoint('/', UNNAMED)]
    assert watch.others(mine, 10.0) == '' and watch.others(mine, 10.0 + UNNAMED_GRACE_S / 2) == ''
    assert watch.others(mine[:2], 11.0 + UNNAMED_GRACE_S / 2) == ''      # named now: the grace starts again
    assert watch.others(mine, 12.0) == '' and watch.others(mine, 12.0 + UNNAMED_GRACE_S) == '/_NODE_NAME_UNKNOWN_'


def test_rearm_while_not_armed_arms_only_on_the_robots_start_answer():
    """~/rearm on a held state while waiting (a robot started held): START, zero on every tick and state
    until started() (the controller manager's answer), which arms on the held state, once."""
    s, _ = make()
    assert s.state(Action.STEP, None, '', MS) == (Operation.ARM, Operation.STEP)
    s.arm_failed()
    assert s.state(Action.STEP, None, '', 2 * MS) == (Operation.ARM, Operation.STEP)
    s.arm_failed()                                                   # waiting, nothing held
    s.state(Action.ZERO, 'fault_latched', '', 3 * MS)                # a held state, still waiting
    operations, why = s.rearm(3 * MS, lambda: None)
    assert operations == (Operation.START,) and why == '' and s.starting
    assert s.tick() == (Operation.ZERO,) and s.state(Action.STEP, None, '', 4 * MS) == (Operation.ZERO,)
    assert s.started() == (Operation.ARM,) and not s.starting and s.started() == ()   # answered once
    s.arm_done(0.004)
    assert s.armed and s.counts['rearms_service'] == 1


def test_rearm_while_armed_arms_at_once_starting_the_robot_without_waiting():
    """Armed, ~/rearm arms at once (u continuous) and starts a robot that may be held; the law does not wait
    for the answer."""
    s, _ = armed()
    assert s.rearm(1001 * MS, lambda: None) == ((Operation.ARM, Operation.START), '')
    assert not s.starting and s.started() == ()


def test_a_fault_before_the_start_answer_leaves_it_nothing_to_arm():
    s, _ = armed()
    s.state(Action.FAULT, 'position_outside_limits', 'a', 1001 * MS)
    s.state(Action.ZERO, 'fault_latched', '', 1002 * MS)
    assert s.rearm(1002 * MS, lambda: None)[0] == (Operation.START,)
    assert s.state(Action.FAULT, 'velocity_absurd', 'b', 1003 * MS) == (Operation.DISARM, Operation.STOP)
    assert s.started() == () and s.mode == Mode.FAULTED              # faulted again before the answer
