"""Which peers the plant waits for before step 0 (rlv_plant.startup_wait, no ROS)."""

from __future__ import annotations

from rlv_plant.startup_wait import DISCOVERY_SETTLE_S, OPTIONAL_RECORDER_WAIT_S, StartupWait

CREATED_S = 100.0
SETTLE_S = 0.5


def wait(roles=('plant', 'guidance', 'controller')) -> StartupWait:
    return StartupWait(roles, CREATED_S, SETTLE_S)


def pending(startup, now_s, names=(), recorder_seen=False, problems=(), seat_taken=False,
            unmatched=()):
    return startup.pending(now_s, list(names), recorder_seen, lambda: list(problems),
                           lambda: seat_taken, list(unmatched))


def test_an_optional_recorder_is_waited_for_while_discovery_settles_or_it_is_seen():
    startup = wait()
    startup.announce('guidance')
    startup.announce('controller')
    assert pending(startup, CREATED_S + 1.0) == (['recorder'], [], [])
    assert pending(startup, CREATED_S + DISCOVERY_SETTLE_S) == ([], [], [])
    seen = CREATED_S + OPTIONAL_RECORDER_WAIT_S - 0.1
    assert pending(startup, seen, recorder_seen=True) == (['recorder'], [], [])
    assert pending(startup, seen + 0.2, recorder_seen=True) == ([], [], [])


def test_a_contract_only_controller_is_seated_after_it_settles():
    startup = wait()
    startup.announce('guidance')
    late = CREATED_S + DISCOVERY_SETTLE_S
    assert pending(startup, late, problems=['no node publishes /rlv/torque_command'],
                   unmatched=['/clock has 0/1 subscribers']) == (
        ['controller'], ['/clock has 0/1 subscribers',
                         'controller seat: no node publishes /rlv/torque_command'],
        ['controller'])
    assert pending(startup, late + 0.1, names=['guidance'], seat_taken=True) == (
        ['controller'], ['controller seat: settling'], [])
    assert pending(startup, late + 0.1 + SETTLE_S) == ([], [], [])
    # A problem again starts the settling over.
    assert pending(startup, late + 1.0, problems=['x'])[1] == ['controller seat: x']
    assert pending(startup, late + 1.1)[1] == ['controller seat: settling']
