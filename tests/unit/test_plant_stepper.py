"""The plant's lockstep stepping without ROS: a real PlantModel and a recording output."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from rlv_plant.plant_parameters import PARAMETERS, build_plant_model
from rlv_plant.stepper import (
    DEGRADED_STEP_PERIOD_S,
    ERROR,
    OK,
    WARN,
    LockstepStepper,
    StepperConfig,
    format_value,
)

PERIOD_NS = 10_000_000
CREATED_S = 100.0
START_S = 100.5
TORQUE = (1.0e4, -2.0e4, 5.0e3)


class RecordingOutput:
    """``PlantOutput`` that records what the node would publish, in order."""

    def __init__(self):
        self.events: list[tuple] = []
        self.statuses: list[tuple] = []
        self.logs: list[tuple] = []
        self.progress_calls: list[tuple] = []
        self.timers: list[float] = []
        self.published = {'/clock': 0}
        self.measured: list[tuple] = []

    def publish_state(self, time_ns, measured, trajectory):
        self.published['/clock'] += 1
        self.events.append(('state', time_ns))
        self.measured.append(measured)

    def publish_step_torques(self, time_ns, applied, disturbance):
        self.events.append(('torques', time_ns, tuple(applied), tuple(disturbance)))

    def status(self, level, message, values):
        self.statuses.append((level, message, values))

    def log(self, level, text):
        self.logs.append((level, text))

    def progress(self, sim_time_s, final_time_s, stepping_wall_s, rtf, recorder_lag_steps):
        self.progress_calls.append((sim_time_s, final_time_s, stepping_wall_s, rtf,
                                    recorder_lag_steps))

    def start_timer(self, period_s):
        self.timers.append(period_s)

    def applied(self):
        return [event[2] for event in self.events if event[0] == 'torques']

    def states(self):
        return [event[1] for event in self.events if event[0] == 'state']


def make(**overrides) -> tuple[LockstepStepper, RecordingOutput]:
    values = {spec.name: spec.default for spec in PARAMETERS}
    values.update({'disturbance_model': 'none', 'duration_s': 1.0,
                   'lockstep_peers': ['guidance', 'controller']})
    values.update(overrides)
    output = RecordingOutput()
    return LockstepStepper(build_plant_model(values), output, StepperConfig.from_values(values),
                           PERIOD_NS, CREATED_S), output


def started(**overrides) -> tuple[LockstepStepper, RecordingOutput]:
    stepper, output = make(**overrides)
    stepper.watchdog(START_S)          # nothing pending: step 0 goes out
    return stepper, output


def answer(stepper, torque=TORQUE, now_s=START_S, guidance=True):
    """Guidance and controller answer the current step."""
    stamp_ns = stepper.step * PERIOD_NS
    if guidance:
        stepper.on_guidance_command(stamp_ns)
    stepper.on_torque_command(stamp_ns, *torque, now_s)


def test_the_module_imports_without_rclpy():
    code = 'import sys, rlv_plant.stepper; assert "rclpy" not in sys.modules, "rclpy loaded"'
    subprocess.run([sys.executable, '-c', code], check=True)


def test_start_waits_for_peers_then_publishes_step_zero():
    stepper, output = make()
    stepper.wait_for_peers(CREATED_S)
    stepper.watchdog(START_S, lambda: (['controller'], [], []))
    assert not stepper.started and output.events == []
    stepper.watchdog(START_S, lambda: ([], [], []))
    assert stepper.started and output.events == [('state', 0)]
    assert [(level, message, values['state']) for level, message, values in output.statuses] == [
        (OK, 'waiting for peers', 'waiting'), (OK, 'running', 'running')]
    assert output.logs == [(OK, 'all peers ready after 0.50 s; stepping')]
    assert output.timers == []                    # lockstep: the torque drives the steps
    assert stepper.awaiting_torque and stepper.final_step == 100


def test_start_up_timeout_aborts_naming_the_peers_that_did_not_appear():
    stepper, output = make(startup_timeout_s=2.0)
    pending = lambda: (['controller', 'guidance'], ['/clock has 0/1 subscribers'],  # noqa: E731
                       ['controller'])
    stepper.watchdog(101.9, pending)
    assert not stepper.finished
    stepper.watchdog(102.1, pending)
    assert stepper.finished and stepper.exit_code == 1
    assert stepper.end_reason == ('start-up timed out after 2.0 s: peers that did not appear: '
                                  'controller; appeared but not ready: guidance; plant '
                                  'endpoints unmatched: /clock has 0/1 subscribers')
    level, message, values = output.statuses[-1]
    assert (level, values['state'], values['steps']) == (ERROR, 'aborted', 0)
    assert 'stepping_wall_s' not in values
    assert output.logs[-1][1].startswith(f'run aborted: {stepper.end_reason} | steps=0 ')


def test_a_step_publishes_the_next_state_first_then_the_step_torques():
    stepper, output = started()
    answer(stepper)
    assert output.events == [('state', 0), ('state', PERIOD_NS), ('torques', 0, TORQUE,
                                                                   (0.0, 0.0, 0.0))]
    assert stepper.step == 1 and stepper.counters['steps'] == 1
    assert stepper.counters['torque_commands_received'] == 1
    assert stepper.counters['guidance_commands_received'] == 1


def test_future_stale_and_duplicate_torques_are_counted_not_integrated():
    stepper, output = started()
    state_before = stepper.model.state.copy()
    stepper.on_torque_command(PERIOD_NS, *TORQUE, START_S)          # future
    assert stepper.counters['future_stamp'] == 1 and stepper.step == 0
    np.testing.assert_array_equal(stepper.model.state, state_before)
    answer(stepper)                                                 # step 0 -> 1
    stepper.on_torque_command(0, 9e5, 0.0, 0.0, START_S)            # stale (step 0 again)
    assert stepper.counters['stale_or_duplicate'] == 1 and stepper.step == 1
    realtime, _ = started(mode='realtime')
    answer(realtime)
    realtime.on_torque_command(0, 9e5, 0.0, 0.0, START_S)           # duplicate before the tick
    assert realtime.counters['stale_or_duplicate'] == 1
    np.testing.assert_array_equal(realtime.pending_torque_Nm, TORQUE)
    assert stepper.counters['torque_commands_received'] == 3
    assert output.applied() == [TORQUE]


def test_non_finite_and_absurd_torques_hold_the_last_valid_one():
    stepper, output = started()
    answer(stepper)
    answer(stepper, (float('nan'), 0.0, 0.0))
    answer(stepper, (2.0e9, 0.0, 0.0))
    answer(stepper, (0.0, 1.0e3, 0.0))
    assert output.applied() == [TORQUE, TORQUE, TORQUE, (0.0, 1.0e3, 0.0)]
    assert stepper.counters['rejected_nonfinite'] == 1
    assert stepper.counters['rejected_absurd'] == 1
    assert stepper.step == 4


def test_the_applied_torque_is_saturated_by_the_model():
    stepper, output = started(torque_limit_Nm=[1.0e4] * 3)
    answer(stepper, (5.0e4, -5.0e4, 1.0e3))
    assert output.applied() == [(1.0e4, -1.0e4, 1.0e3)]


def test_drawn_torque_drops_hold_the_last_command_and_are_counted():
    stepper, output = started(torque_drop_probability=0.5, torque_drop_seed=3,
                              torque_limit_mode='none')
    torques = [(1.0e4 * (k + 1), 0.0, 0.0) for k in range(20)]
    for torque in torques:
        answer(stepper, torque)
    lost = np.random.default_rng(3).random(len(torques)) < 0.5     # one draw per message
    held, expected = (0.0, 0.0, 0.0), []
    for torque, dropped in zip(torques, lost):
        held = held if dropped else torque
        expected.append(held)
    assert output.applied() == expected
    assert stepper.counters['torque_drops'] == int(lost.sum()) > 0


def test_realtime_runs_have_no_torque_drops():
    stepper, _ = make(mode='realtime', torque_drop_probability=1.0)
    assert stepper.non_ideal.lost_torque_message(np.zeros(3)) is None


def test_the_state_goes_out_as_the_sensors_measure_it():
    stepper, output = started(measurement_delay_steps=1)
    truths = [stepper.model.attitude_rad.copy()]
    for _ in range(3):
        answer(stepper)
        truths.append(stepper.model.attitude_rad.copy())
    attitudes = [attitude for attitude, _ in output.measured]
    assert len(attitudes) == 4 and np.array_equal(attitudes[0], truths[0])
    for k in range(1, 4):
        assert np.array_equal(attitudes[k], truths[k - 1]), k


def test_the_recorder_window_stops_the_plant_until_the_acknowledgement():
    stepper, output = started(lockstep_peers=['guidance', 'controller', 'recorder'],
                              recorder_window_steps=3)
    for _ in range(3):
        answer(stepper)
    # Step 3 is 4 steps ahead of the (missing) acknowledgement: torques out, no state.
    assert stepper.waiting_for_recorder and stepper.step == 3
    assert output.states() == [0, PERIOD_NS, 2 * PERIOD_NS]
    assert output.events[-1] == ('torques', 2 * PERIOD_NS, TORQUE, (0.0, 0.0, 0.0))
    answer(stepper)                              # not awaited while waiting for the recorder
    assert stepper.counters['stale_or_duplicate'] == 1 and stepper.step == 3
    stepper.on_recorder_ack(0, START_S)          # acked step 0: 3 - 0 <= 3, resume
    assert not stepper.waiting_for_recorder and output.states()[-1] == 3 * PERIOD_NS
    answer(stepper)
    assert stepper.step == 4 and stepper.waiting_for_recorder


def test_a_silent_recorder_is_lost_after_the_peer_timeout():
    stepper, output = started(lockstep_peers=['guidance', 'controller', 'recorder'],
                              recorder_window_steps=1)
    answer(stepper, now_s=101.0)                 # step 1 is 2 steps ahead of ack -1
    assert stepper.waiting_for_recorder
    stepper.watchdog(110.9)
    assert not stepper.finished
    stepper.watchdog(111.1)
    assert stepper.finished and stepper.exit_code == 1 and stepper.counters['peers_lost'] == 1
    assert stepper.end_reason == ('peer lost: no acknowledgement (last acked step -1) from the '
                                  'recorder for step 1 (t=0.010 s) within 10.0 s')
    assert output.statuses[-1][2]['lost_peer'] == 'recorder'


def test_a_lost_recorder_under_hold_releases_the_waiting_plant():
    stepper, output = started(lockstep_peers=['guidance', 'controller', 'recorder'],
                              recorder_window_steps=1, peer_loss_policy='hold')
    answer(stepper)
    assert stepper.waiting_for_recorder and output.states() == [0]
    stepper.watchdog(111.0)
    assert not stepper.finished and not stepper.recorder_in_loop
    assert output.states() == [0, PERIOD_NS] and stepper.awaiting_torque
    assert output.timers == []                   # the controller still answers
    for _ in range(5):
        answer(stepper)
    assert stepper.step == 6 and output.statuses[-1][2]['state'] == 'degraded'


@pytest.mark.parametrize('policy,applied', [('hold', TORQUE), ('zero_torque', (0.0, 0.0, 0.0))])
def test_a_lost_controller_under_a_fly_on_policy_steps_from_the_timer(policy, applied):
    stepper, output = started(peer_loss_policy=policy)
    answer(stepper, now_s=101.0)
    stepper.on_guidance_command(PERIOD_NS)       # the guidance answered step 1
    stepper.watchdog(111.1)
    reason = 'no torque command from the controller for step 1 (t=0.010 s) within 10.0 s'
    assert not stepper.finished and stepper.lost_roles == {'controller'}
    assert output.logs[-1] == (ERROR, f'peer lost: {reason}; policy {policy}: flying on')
    level, message, values = output.statuses[-1]
    assert (level, message) == (WARN, f'degraded: controller lost ({reason}); policy {policy}')
    assert (values['state'], values['lost_peer'], values['peers_lost']) == (
        'degraded', 'controller', 1)
    assert output.timers == [DEGRADED_STEP_PERIOD_S]
    for _ in range(3):
        stepper.on_timer(111.2)
    assert output.applied() == [TORQUE] + [applied] * 3
    assert stepper.counters['steps_without_controller'] == 3 and stepper.step == 4
    assert not stepper.awaiting_torque           # nobody answers a degraded step
    stepper.watchdog(200.0)                      # no second loss while degraded
    assert stepper.counters['peers_lost'] == 1


def test_a_silent_controller_aborts_the_run_under_abort():
    stepper, output = started()
    answer(stepper, now_s=101.0)
    stepper.on_guidance_command(PERIOD_NS)
    stepper.watchdog(111.1)
    assert stepper.finished and stepper.exit_code == 1
    assert stepper.end_reason == ('peer lost: no torque command from the controller for step 1 '
                                  '(t=0.010 s) within 10.0 s')
    values = output.statuses[-1][2]
    assert (values['state'], values['lost_peer'], values['steps']) == ('aborted', 'controller', 1)
    assert output.timers == []


def test_the_torque_is_blamed_on_the_guidance_when_its_command_is_missing():
    stepper, _ = started()
    answer(stepper, now_s=101.0)                 # guidance answered step 0, not step 1
    assert stepper.silent_role() == 'guidance'
    stepper.watchdog(111.1)
    assert stepper.end_reason == ('peer lost: no guidance command from the guidance for step 1 '
                                  '(t=0.010 s) within 10.0 s')
    without_guidance, _ = started(lockstep_peers=['controller'])
    answer(without_guidance, guidance=False)
    assert without_guidance.silent_role() == 'controller'


def test_realtime_deadline_misses_hold_the_torque_then_hand_over_to_the_policy():
    # peer_timeout_s * realtime_factor / period = 5 ticks: the 6th consecutive miss loses.
    stepper, output = started(mode='realtime', peer_timeout_s=0.05,
                              peer_loss_policy='zero_torque')
    assert output.timers == [0.01]
    answer(stepper)
    stepper.on_timer(START_S)
    assert stepper.consecutive_misses == 0 and output.applied() == [TORQUE]
    for tick in range(5):
        stepper.on_guidance_command(stepper.step * PERIOD_NS)
        stepper.on_timer(START_S)
    assert stepper.counters['deadline_misses'] == 5 and stepper.counters['peers_lost'] == 0
    assert output.applied() == [TORQUE] * 6      # held while the controller may come back
    stepper.on_guidance_command(stepper.step * PERIOD_NS)
    stepper.on_timer(START_S)
    assert stepper.counters['peers_lost'] == 1 and stepper.lost_roles == {'controller'}
    assert output.logs[-1] == (ERROR, 'peer lost: 6 consecutive deadline misses from the '
                                      'controller (t=0.060 s); policy zero_torque: flying on')
    assert output.applied()[-1] == (0.0, 0.0, 0.0) and stepper.step == 7
    assert stepper.counters['steps_before_loss_acted'] == 6
    assert output.timers == [0.01]               # realtime: the realtime timer steps on
    stepper.on_timer(START_S)                    # the policy flies: not a deadline miss
    assert stepper.counters['deadline_misses'] == 6
    assert stepper.counters['steps_without_controller'] == 1
    answer(stepper)                              # a late controller is used again
    stepper.on_timer(START_S)
    assert output.applied()[-1] == TORQUE and stepper.consecutive_misses == 0


def test_realtime_deadline_misses_abort_under_abort():
    stepper, _ = started(mode='realtime', realtime_factor=2.0, peer_timeout_s=0.02)
    for _ in range(5):                           # 0.02 * 2 / 0.01 = 4: the 5th miss loses
        stepper.on_timer(START_S)
    assert stepper.finished and stepper.exit_code == 1 and stepper.step == 4
    assert stepper.end_reason == ('peer lost: 5 consecutive deadline misses from the guidance '
                                  '(t=0.040 s)')
    assert stepper.counters['deadline_misses'] == 5


def test_the_final_step_finishes_the_run():
    stepper, output = started(duration_s=0.02)
    for _ in range(3):
        answer(stepper, now_s=102.5)
    assert stepper.finished and stepper.exit_code == 0 and stepper.end_reason == 'finished'
    assert output.states() == [0, PERIOD_NS, 2 * PERIOD_NS]
    assert output.events[-1][:2] == ('torques', 2 * PERIOD_NS)
    level, message, values = output.statuses[-1]
    assert (level, message, values['state']) == (OK, 'finished', 'finished')
    assert values['steps'] == 3 and values['final_step'] == 2 and values['period_ns'] == PERIOD_NS
    assert values['sim_time_s'] == pytest.approx(0.02)
    assert values['stepping_wall_s'] == pytest.approx(2.0)
    assert values['startup_wall_s'] == pytest.approx(0.5)
    assert values['published:/clock'] == 3
    assert output.logs[-1] == (OK, 'run finished: finished | steps=3 deadline_misses=0 '
                                   'rejected_nonfinite=0 rejected_absurd=0 '
                                   'rejected_wrong_frame=0 torque_drops=0 stale_or_duplicate=0 '
                                   'future_stamp=0 torque_commands_received=3 '
                                   'guidance_commands_received=3 peers_lost=0 '
                                   'steps_without_controller=0 steps_before_loss_acted=0 '
                                   'rejected_malformed=0 final_step=2 recorder_in_window=0 '
                                   'period_ns=10000000 '
                                   'sim_time_s=0.020000 stepping_wall_s=2.000000 '
                                   'startup_wall_s=0.500000 published:/clock=3')
    answer(stepper)
    assert stepper.counters['torque_commands_received'] == 3      # after the end: ignored
    stepper.interrupt('interrupted', 103.0)
    assert stepper.end_reason == 'finished' and len(output.statuses) == 2    # running, finished


def test_the_process_stays_until_the_recorder_confirms_the_whole_run():
    """The final status lives only in the plant's writers: exiting before the recorder
    acknowledged past the last step lost it on a loaded machine."""
    peers = ['guidance', 'controller', 'recorder']
    stepper, _ = started(duration_s=0.02, lockstep_peers=peers)
    assert not stepper.released(102.0)
    for _ in range(3):
        answer(stepper, now_s=102.5)
    assert stepper.finished and stepper.counters['steps'] == 3
    stepper.on_recorder_ack(2 * PERIOD_NS, 102.6)             # the last step: not yet all
    assert not stepper.released(102.6) and not stepper.recorder_holds_whole_run()
    assert stepper.released(102.6, lambda: False)             # it left the graph
    timeout_s = stepper.config.peer_timeout_s
    assert stepper.released(102.5 + timeout_s + 0.01)          # or the fallback passed
    stepper.on_recorder_ack(3 * PERIOD_NS, 102.7)             # steps x period: complete
    assert stepper.released(102.7) and stepper.recorder_holds_whole_run()

    stepper, _ = started(duration_s=0.02, lockstep_peers=peers)
    for _ in range(3):
        answer(stepper, now_s=102.5)
    stepper.peer_died('recorder', 'recorder process ended (exit code 1)', 102.6)
    assert stepper.released(102.6)                             # reported dead: no wait
    assert not stepper.recorder_holds_whole_run()              # so the plant flushes all

    stepper, _ = started(duration_s=0.02, lockstep_peers=peers)
    stepper.peer_lost('recorder', 'no acknowledgement', 101.0)    # policy abort
    assert stepper.finished and stepper.released(101.0)

    stepper, _ = started(duration_s=0.02)                      # no recorder in the window
    for _ in range(3):
        answer(stepper, now_s=102.5)
    assert stepper.released(102.5)


def test_an_invalid_state_aborts_and_publishes_no_state_after_it():
    stepper, output = started(initial_body_rate_degps=[0.0, 0.0, 1000.0],
                              translational_dynamics=False)
    while not stepper.finished:
        answer(stepper, (0.0, 0.0, 0.0))
    assert stepper.exit_code == 1 and stepper.step < stepper.final_step
    invalid_at_s = (stepper.step + 1) * 0.01
    assert stepper.end_reason.startswith(f'plant state invalid at t={invalid_at_s:.3f} s: ')
    assert output.states()[-1] == stepper.step * PERIOD_NS
    assert output.events[-1][:2] == ('torques', stepper.step * PERIOD_NS)
    assert output.statuses[-1][2]['state'] == 'aborted' and 'sideslip' in stepper.end_reason


def test_an_interrupt_ends_the_run_as_interrupted():
    stepper, output = started()
    stepper.interrupt('interrupted by signal', 101.0)
    assert stepper.finished and stepper.exit_code == 1
    level, message, values = output.statuses[-1]
    assert (level, message, values['state']) == (WARN, 'interrupted by signal', 'interrupted')
    assert output.logs[-1][1].startswith('run aborted: interrupted by signal | steps=0 ')


def test_progress_reports_simulated_and_wall_time():
    stepper, output = started(progress_period_s=0.02)
    answer(stepper, now_s=101.0)
    answer(stepper, now_s=101.5)
    assert output.progress_calls[0] == (0.0, 1.0, 0.0, 0.0, 1)     # no ack yet: -1
    assert len(output.progress_calls) == 2
    sim_s, final_s, wall_s, rtf, lag = output.progress_calls[1]
    assert (sim_s, final_s, wall_s, lag) == (pytest.approx(0.02), pytest.approx(1.0), 1.0, 3)
    assert rtf == pytest.approx(0.02)


def test_status_values_are_numbers_formatted_with_six_decimals_as_text():
    stepper, _ = started()
    values = stepper.status_values(101.0)
    assert isinstance(values['sim_time_s'], float) and isinstance(values['steps'], int)
    assert list(values)[:12] == ['steps', 'deadline_misses', 'rejected_nonfinite',
                                 'rejected_absurd', 'rejected_wrong_frame', 'torque_drops',
                                 'stale_or_duplicate', 'future_stamp',
                                 'torque_commands_received', 'guidance_commands_received',
                                 'peers_lost', 'steps_without_controller']
    assert format_value(values['stepping_wall_s']) == '0.500000'
    assert format_value(7) == '7' and format_value(20.0) == '20.000000'


def test_a_recorder_ready_before_step_0_joins_the_window_uninvited():
    stepper, output = make()                          # lockstep_peers: guidance, controller
    assert not stepper.recorder_in_loop
    stepper.on_recorder_ready()
    stepper.watchdog(START_S, lambda: ([], [], []))
    assert stepper.recorder_in_loop and stepper.status_values(START_S)['recorder_in_window'] == 1


def test_a_recorder_ready_after_step_0_stays_out_of_the_window():
    stepper, output = make()
    stepper.watchdog(START_S, lambda: ([], [], []))
    stepper.on_recorder_ready()
    assert not stepper.recorder_in_loop


def test_an_optional_recorder_that_falls_silent_leaves_the_window_without_abort():
    stepper, output = make(recorder_window_steps=1)
    stepper.on_recorder_ready()
    stepper.watchdog(START_S, lambda: ([], [], []))
    for step in range(3):
        stepper.on_torque_command(step * stepper.period_ns, 0.0, 0.0, 0.0, START_S)
    assert stepper.waiting_for_recorder
    stepper.watchdog(START_S + 100.0)
    assert not stepper.finished and not stepper.recorder_in_loop
    assert not stepper.waiting_for_recorder and stepper.counters['peers_lost'] == 1


@pytest.mark.parametrize('policy', ['abort', 'hold', 'zero_torque'])
def test_a_peer_death_told_by_the_runner_is_acted_on_at_once_in_lockstep(policy):
    stepper, output = started(peer_loss_policy=policy)
    answer(stepper)
    answer(stepper)                              # the plant now waits for step 2's torque
    stepper.peer_died('controller', 'controller process ended (killed by SIGKILL)', START_S)
    assert stepper.counters['steps_before_loss_acted'] == 0
    assert (stepper.counters['peers_lost'] == 1
            and output.statuses[-1][2]['lost_peer'] == 'controller')
    if policy == 'abort':
        assert stepper.finished and stepper.exit_code == 1 and stepper.step == 2
        assert stepper.end_reason == 'peer lost: controller process ended (killed by SIGKILL)'
        return
    assert not stepper.finished and output.timers == [DEGRADED_STEP_PERIOD_S]
    stepper.peer_died('controller', 'again', START_S)          # once per role
    stepper.peer_died('guidance', 'guidance ended', START_S)   # no second degraded timer
    assert stepper.counters['peers_lost'] == 2 and len(output.timers) == 1
    for _ in range(3):
        stepper.on_timer(START_S)
    expected = TORQUE if policy == 'hold' else (0.0, 0.0, 0.0)
    assert output.applied() == [TORQUE, TORQUE] + [expected] * 3
    assert stepper.counters['steps_without_controller'] == 3


@pytest.mark.parametrize('policy', ['abort', 'hold', 'zero_torque'])
def test_a_peer_death_told_by_the_runner_ends_the_held_steps_in_realtime(policy):
    stepper, output = started(mode='realtime', peer_loss_policy=policy)
    answer(stepper)
    stepper.on_timer(START_S)
    for _ in range(4):                           # the controller died: 4 ticks hold the torque
        stepper.on_guidance_command(stepper.step * PERIOD_NS)
        stepper.on_timer(START_S)
    stepper.peer_died('controller', 'controller process ended (exit code 1)', START_S)
    assert stepper.counters['steps_before_loss_acted'] == 4
    assert stepper.counters['deadline_misses'] == 4 and stepper.step == 5
    if policy == 'abort':
        assert stepper.finished and stepper.exit_code == 1
        return
    stepper.on_timer(START_S)
    stepper.on_timer(START_S)
    expected = TORQUE if policy == 'hold' else (0.0, 0.0, 0.0)
    assert output.applied() == [TORQUE] * 5 + [expected] * 2
    assert stepper.counters['steps_without_controller'] == 2
    assert stepper.counters['deadline_misses'] == 4


def test_a_peer_death_before_step_zero_fails_the_start_up_and_unknown_roles_are_ignored():
    stepper, output = make(lockstep_peers=['controller'])
    stepper.peer_died('guidance', 'guidance process ended (exit code 2)', START_S)
    assert not stepper.finished                  # not a peer of this plant
    stepper.peer_died('controller', 'controller process ended (exit code 2)', START_S)
    assert stepper.finished and stepper.exit_code == 1
    assert stepper.end_reason == 'start-up failed: controller process ended (exit code 2)'


def test_peer_loss_notices_are_read_once_per_role(tmp_path):
    from rlv_common import status_file
    notices = status_file.PeerLossNotices(str(tmp_path))
    assert notices.poll() == []
    status_file.notify_peer_lost(str(tmp_path), 'controller', 'controller died')
    assert notices.poll() == [('controller', 'controller died')]
    assert notices.poll() == []
    status_file.notify_peer_lost(str(tmp_path), 'recorder', 'recorder died')
    assert notices.poll() == [('recorder', 'recorder died')]
    assert status_file.PeerLossNotices(None).poll() == []
