"""The plant's lockstep stepping as a pure class (no rclpy, no clocks, no publishing).

Protocol: docs/design.md, section 4 "Lockstep protocol". The plant publishes
the state stamped t_k; the torque stamped t_k comes back; the plant passes it
through its actuator, integrates to t_{k+1} with the disturbance and publishes
that state first, then the applied / disturbance torques of step k.
``LockstepStepper`` holds everything this needs (step, torque validation,
recorder window, realtime deadlines, peer loss, end of run, counters) and talks
to the node through a narrow ``PlantOutput``; wall time comes in as float seconds.
It applies the model's non-idealities (``rlv_plant.non_ideal``, docs/design.md §5
"Non-idealities") where each acts: the measured state as the state goes out, the
message stages as the torque arrives, the torque stages before the integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Callable, Protocol

import numpy as np

from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK
from rlv_common.protocol import (
    CONTROLLER,
    GUIDANCE,
    RECORDER,
    RUN_ABORTED,
    RUN_DEGRADED,
    RUN_FINISHED,
    RUN_INTERRUPTED,
    RUN_RUNNING,
    RUN_WAITING,
)
from rlv_plant.plant_model import InvalidStateError, PlantModel

# diagnostic_msgs/DiagnosticStatus levels; the node sends bytes([level]).
OK, WARN, ERROR = 0, 1, 2

DEGRADED_STEP_PERIOD_S = 1e-4     # lockstep without a controller: step from a fast timer
COUNTERS = ('steps', 'deadline_misses', 'rejected_nonfinite', 'rejected_absurd',
            'rejected_wrong_frame', 'torque_drops',
            'stale_or_duplicate', 'future_stamp', 'torque_commands_received',
            'guidance_commands_received', 'peers_lost', 'steps_without_controller',
            'steps_before_loss_acted', 'rejected_malformed')
CONTROL_ROLES = (GUIDANCE, CONTROLLER)     # without either, no torque answers a step


def format_value(value) -> str:
    """A status value as text (status message, log summary): floats with 6 decimals."""
    return f'{value:.6f}' if isinstance(value, float) else str(value)


class PlantOutput(Protocol):
    """What the stepper asks of the node."""

    published: dict[str, int]       # messages published per topic name

    def publish_state(self, time_ns: int, measured: tuple[np.ndarray, np.ndarray],
                      trajectory: bool) -> None:
        """/clock, the ``measured`` (attitude, body rate) and, with a sensor model, the
        model's truth (and with ``trajectory`` geodetic, path, air data)."""

    def publish_step_torques(self, time_ns: int, applied: np.ndarray,
                             disturbance: np.ndarray) -> None: ...

    def status(self, level: int, message: str, values: dict) -> None:
        """The run status; ``values`` holds 'state', the status values and 'lost_peer'."""

    def log(self, level: int, text: str) -> None: ...

    def progress(self, sim_time_s: float, final_time_s: float, stepping_wall_s: float,
                 rtf: float, recorder_lag_steps: int) -> None:
        """``recorder_lag_steps``: steps ahead of the recorder's last acknowledgement."""

    def start_timer(self, period_s: float) -> None:
        """Call ``on_timer`` every ``period_s`` wall seconds from now on."""


@dataclass(frozen=True)
class StepperConfig:
    """The plant parameters the stepping rules read (``plant_parameters.PARAMETERS``)."""

    mode: str
    duration_s: float
    realtime_factor: float
    lockstep_peers: tuple[str, ...]
    startup_timeout_s: float
    peer_timeout_s: float
    peer_loss_policy: str
    recorder_window_steps: int
    max_abs_torque_Nm: float
    auxiliary_every_steps: int
    progress_period_s: float

    @classmethod
    def from_values(cls, values: dict) -> 'StepperConfig':
        """From the plant's validated parameters (every other key is ignored)."""
        chosen = {item.name: values[item.name] for item in fields(cls)}
        chosen['lockstep_peers'] = tuple(chosen['lockstep_peers'])
        return cls(**chosen)


class LockstepStepper:
    """Steps ``model`` under the lockstep (or realtime) protocol.

    ``config``: what the stepping rules read of the plant's parameters.
    Entry points, each with the wall time ``now_s``: ``wait_for_peers``,
    ``watchdog``, ``on_torque_command``, ``on_guidance_command``,
    ``on_recorder_ack``, ``on_timer``, ``peer_died``, ``interrupt``; ``released``
    says when the process may exit after the end.

    ``steps_before_loss_acted``: the steps flown without an answer from the
    guidance / controller side when its loss was acted on (realtime: the
    consecutive deadline misses; lockstep: 0, the plant waits for the torque).
    """

    def __init__(self, model: PlantModel, output: PlantOutput, config: StepperConfig,
                 period_ns: int, created_wall_s: float):
        self.model, self.output, self.config = model, output, config
        self.period_ns = period_ns
        self.period_s = period_ns * 1e-9
        self.final_step = int(round(config.duration_s * 1e9 / period_ns))
        self.mode = config.mode
        self.peers = config.lockstep_peers
        self.recorder_in_loop = RECORDER in self.peers
        self.step = 0
        self.started = self.finished = False
        self.end_reason: str | None = None
        self.ended_wall_s: float | None = None
        self.exit_code = EXIT_OK
        self.awaiting_torque = False
        self.waiting_for_recorder = False
        self.last_recorder_ack_step = -1
        self.pending_torque_Nm: np.ndarray | None = None     # realtime: arrived before the tick
        self.last_valid_torque_Nm = np.zeros(3)
        self.held_command_Nm = np.zeros(3)       # what the last step commanded (drops hold it)
        self.non_ideal = model.non_ideal
        self.last_guidance_stamp_ns = -1
        self.consecutive_misses = 0
        self.lost_roles: set[str] = set()
        self.control_lost = False      # the guidance or the controller is lost
        self.degraded = False          # lockstep, controller side lost: the fast timer steps
        self.counters = dict.fromkeys(COUNTERS, 0)
        self.created_wall_s = created_wall_s
        self.stepping_started_wall_s: float | None = None
        self.step_wall_s: float | None = None
        self.next_progress_ns = 0
        self.progress_period_ns = int(config.progress_period_s * 1e9)

    # ----------------------------------------------------------------- start-up
    def wait_for_peers(self, now_s: float) -> None:
        self.publish_status(OK, 'waiting for peers', RUN_WAITING, now_s)

    def watchdog(self, now_s: float,
                 pending: Callable[[], tuple[list, list, list]] = lambda: ([], [], [])) -> None:
        """Periodic check. Before step 0 ``pending()`` gives (required peers not ready,
        unmatched endpoints, the not-ready peers absent from the graph): stepping starts
        when the first two are empty, the run fails after ``startup_timeout_s`` naming the
        absent peers. In lockstep, a peer silent for ``peer_timeout_s`` is lost."""
        if self.finished:
            return
        if not self.started:
            missing, unmatched, absent = pending()
            timeout = self.config.startup_timeout_s
            if not missing and not unmatched:
                self.start(now_s)
            elif now_s - self.created_wall_s > timeout:
                not_ready = [role for role in missing if role not in absent]
                self.end_run(ERROR, f'start-up timed out after {timeout} s: peers that did not '
                                    f'appear: {", ".join(absent) or "none"}; appeared but not '
                                    f'ready: {", ".join(not_ready) or "none"}; plant endpoints '
                                    f'unmatched: {"; ".join(unmatched) or "none"}', now_s)
            return
        if self.mode != 'lockstep' or (self.degraded and not self.waiting_for_recorder):
            return
        if now_s - self.step_wall_s > self.config.peer_timeout_s:
            if self.waiting_for_recorder:
                role = RECORDER
                what = f'acknowledgement (last acked step {self.last_recorder_ack_step})'
            else:
                role = self.silent_role()
                what = 'torque command' if role == CONTROLLER else 'guidance command'
            self.peer_lost(role, f'no {what} from the {role} for step {self.step} '
                                 f'(t={self.step * self.period_s:.3f} s) within '
                                 f'{self.config.peer_timeout_s} s{self.ignored_torques(role)}',
                           now_s)

    def ignored_torques(self, role: str) -> str:
        """What a silent controller did send instead (the stamp rule: the state stamped t_k
        is answered by one torque stamped t_k), as a clause of the loss reason."""
        stale, future = self.counters['stale_or_duplicate'], self.counters['future_stamp']
        if role != CONTROLLER or not stale + future:
            return ''
        return (f'; it sent {stale} torque(s) with a stale or repeated stamp and {future} with '
                f'a future stamp (docs/interface.md: the state stamped t_k is answered by one '
                f'torque stamped t_k)')

    def start(self, now_s: float) -> None:
        self.started = True
        self.stepping_started_wall_s = now_s
        self.output.log(OK, f'all peers ready after {now_s - self.created_wall_s:.2f} s; '
                            f'stepping')
        self.publish_status(OK, 'running', RUN_RUNNING, now_s)
        self.publish_state(now_s)
        if self.mode != 'lockstep':
            self.output.start_timer(self.period_s / self.config.realtime_factor)

    # ----------------------------------------------------------------- peers
    def on_malformed_message(self) -> None:
        """Bytes on a topic the plant reads that are not its CDR: no stamp to answer a step
        with, nothing to integrate; counted (the step still waits for its own torque)."""
        self.counters['rejected_malformed'] += 1

    def on_guidance_command(self, stamp_ns: int) -> None:
        """Only to tell a silent guidance from a silent controller when the torque is late."""
        self.counters['guidance_commands_received'] += 1
        self.last_guidance_stamp_ns = stamp_ns

    def silent_role(self) -> str:
        """Who the awaited torque is stuck on: the guidance if its command is missing."""
        if GUIDANCE in self.peers and self.last_guidance_stamp_ns < self.step * self.period_ns:
            return GUIDANCE
        return CONTROLLER

    def peer_died(self, role: str, reason: str, now_s: float) -> None:
        """The runner saw ``role``'s process end: act now, not after ``peer_timeout_s``."""
        if role == RECORDER and self.finished:
            self.recorder_in_loop = False       # nobody left to confirm the recording
            return
        if self.finished or role not in self.peers or role in self.lost_roles:
            return
        if not self.started:
            self.end_run(ERROR, f'start-up failed: {reason}', now_s, lost=role)
            return
        self.peer_lost(role, reason, now_s)

    def peer_lost(self, role: str, reason: str, now_s: float) -> None:
        """Apply ``peer_loss_policy`` to a peer that stopped answering."""
        policy = self.config.peer_loss_policy
        self.counters['peers_lost'] += 1
        if role == RECORDER and RECORDER not in self.peers:
            # A recorder that joined without being required only leaves the window.
            self.output.log(ERROR, f'peer lost: {reason}; the optional recorder leaves the '
                                   f'window, flying on')
            self.release_recorder(now_s)
            return
        if role in CONTROL_ROLES and not self.control_lost:
            self.counters['steps_before_loss_acted'] = self.consecutive_misses
        if policy == 'abort':
            if role == RECORDER:
                self.recorder_in_loop = False   # nobody to wait for at the end
            self.end_run(ERROR, f'peer lost: {reason}', now_s, lost=role)
            return
        self.lost_roles.add(role)
        self.output.log(ERROR, f'peer lost: {reason}; policy {policy}: flying on')
        self.publish_status(WARN, f'degraded: {role} lost ({reason}); policy {policy}',
                            RUN_DEGRADED, now_s, lost=role)
        if role == RECORDER:
            self.release_recorder(now_s)
            return
        self.control_lost = True
        if self.mode == 'lockstep' and not self.degraded:
            # Without the controller nothing answers: step from a fast wall-clock timer.
            self.degraded = True
            self.output.start_timer(DEGRADED_STEP_PERIOD_S)

    def release_recorder(self, now_s: float) -> None:
        self.recorder_in_loop = False
        if self.waiting_for_recorder:
            self.waiting_for_recorder = False
            self.publish_state(now_s)

    def policy_torque(self) -> np.ndarray:
        if self.config.peer_loss_policy == 'zero_torque':
            return np.zeros(3)
        return self.last_valid_torque_Nm

    def on_recorder_ready(self) -> None:
        """A recorder announced: before step 0 it joins the window, required or not."""
        if not self.started:
            self.recorder_in_loop = True

    def on_recorder_ack(self, stamp_ns: int, now_s: float) -> None:
        self.last_recorder_ack_step = stamp_ns // self.period_ns
        if self.waiting_for_recorder and (self.step - self.last_recorder_ack_step
                                          <= self.config.recorder_window_steps):
            self.waiting_for_recorder = False
            self.publish_state(now_s)

    # ----------------------------------------------------------------- stepping
    def publish_state(self, now_s: float) -> None:
        time_ns = self.step * self.period_ns
        measured = self.non_ideal.measurement(self.model.attitude_rad, self.model.body_rate_radps)
        self.output.publish_state(time_ns, measured,
                                  self.step % self.config.auxiliary_every_steps == 0)
        # Degraded (controller lost): nobody answers, the degraded timer steps on.
        self.awaiting_torque = not self.degraded
        self.step_wall_s = now_s
        if time_ns >= self.next_progress_ns and self.progress_period_ns > 0:
            self.next_progress_ns += self.progress_period_ns
            elapsed = now_s - self.stepping_started_wall_s
            sim_s = time_ns * 1e-9
            self.output.progress(sim_s, self.final_step * self.period_s, elapsed,
                                 sim_s / elapsed if elapsed > 0 else 0.0,
                                 self.step - self.last_recorder_ack_step)

    def on_torque_command(self, stamp_ns: int, torque_x: float, torque_y: float,
                          torque_z: float, now_s: float, frame_ok: bool = True) -> None:
        """A torque command: for the awaited step or counted and dropped; one that is not
        finite, absurd or in another frame than the body's answers its step with the last
        valid torque (counted)."""
        if not self.started or self.finished:
            return
        self.counters['torque_commands_received'] += 1
        expected_ns = self.step * self.period_ns
        if stamp_ns > expected_ns:
            self.counters['future_stamp'] += 1
            return
        if stamp_ns < expected_ns or not self.awaiting_torque:
            self.counters['stale_or_duplicate'] += 1
            return
        torque = np.array((torque_x, torque_y, torque_z))
        replacement = self.non_ideal.lost_torque_message(self.held_command_Nm)
        if replacement is not None:
            # Lost on the way (a drawn drop): the step still completes, not a lost peer.
            self.counters['torque_drops'] += 1
            torque = replacement
        elif not frame_ok:
            self.counters['rejected_wrong_frame'] += 1
            torque = self.last_valid_torque_Nm
        elif not (math.isfinite(torque_x) and math.isfinite(torque_y)
                  and math.isfinite(torque_z)):
            self.counters['rejected_nonfinite'] += 1
            torque = self.last_valid_torque_Nm
        elif max(abs(torque_x), abs(torque_y), abs(torque_z)) > self.config.max_abs_torque_Nm:
            self.counters['rejected_absurd'] += 1
            torque = self.last_valid_torque_Nm
        else:
            self.last_valid_torque_Nm = torque
        self.held_command_Nm = torque
        if self.mode == 'lockstep':
            self.complete_step(torque, now_s)
        else:
            self.pending_torque_Nm = torque
            self.awaiting_torque = False

    def on_timer(self, now_s: float) -> None:
        """The realtime tick, or in lockstep the degraded stepping without a controller."""
        if self.mode == 'lockstep':
            self.step_without_controller(now_s)
        else:
            self.realtime_tick(now_s)

    def step_without_controller(self, now_s: float) -> None:
        if self.finished or self.waiting_for_recorder:
            return
        self.counters['steps_without_controller'] += 1
        self.complete_step(self.policy_torque(), now_s)

    def realtime_tick(self, now_s: float) -> None:
        if self.finished:
            return
        torque = self.pending_torque_Nm
        self.pending_torque_Nm = None
        if torque is not None:
            self.consecutive_misses = 0
        elif self.control_lost:
            # The policy flies this step: no deadline was missed by a live peer.
            self.counters['steps_without_controller'] += 1
            torque = self.policy_torque()
        else:
            # Missed deadline: hold the last torque, count it.
            self.counters['deadline_misses'] += 1
            self.consecutive_misses += 1
            torque = self.last_valid_torque_Nm
            lost_after = self.config.peer_timeout_s * self.config.realtime_factor / (
                self.period_s)
            if self.consecutive_misses > lost_after:
                role = self.silent_role()
                self.peer_lost(role, f'{self.consecutive_misses} consecutive deadline misses '
                                     f'from the {role} (t={self.step * self.period_s:.3f} s)',
                               now_s)
                if self.finished:
                    return
                torque = self.policy_torque()
        self.complete_step(torque, now_s)

    def complete_step(self, commanded_Nm: np.ndarray, now_s: float) -> None:
        """Pass the command of step k through the torque stages, integrate to k+1 with the
        disturbance, publish.

        The state of k+1 goes out first (the controller and the guidance wait
        for it); the applied and disturbance torques of step k, read only by
        the recorder, follow, off the critical path of the lockstep cycle.
        """
        self.awaiting_torque = False
        time_ns = self.step * self.period_ns
        time_s = time_ns * 1e-9
        applied = self.non_ideal.applied_torque(commanded_Nm, time_s, self.period_s)
        disturbance = self.model.disturbance_torque(time_s)
        self.counters['steps'] = self.step + 1
        if self.step >= self.final_step:
            self.output.publish_step_torques(time_ns, applied, disturbance)
            self.end_run(OK, 'finished', now_s)
            return
        try:
            self.model.advance(time_s, self.period_s, applied)
        except InvalidStateError as error:
            self.output.publish_step_torques(time_ns, applied, disturbance)
            self.end_run(ERROR, f'plant state invalid at t={time_s + self.period_s:.3f} s: '
                                f'{error}', now_s)
            return
        self.step += 1
        if self.mode == 'lockstep' and self.recorder_in_loop and (
                self.step - self.last_recorder_ack_step > self.config.recorder_window_steps):
            self.output.publish_step_torques(time_ns, applied, disturbance)
            self.waiting_for_recorder = True
            self.step_wall_s = now_s
            return
        self.publish_state(now_s)
        self.output.publish_step_torques(time_ns, applied, disturbance)

    # ----------------------------------------------------------------- the end
    def released(self, now_s: float, recorder_connected: Callable[[], bool] = lambda: True
                 ) -> bool:
        """After the end, may the process exit? Not before the recorder in the window
        confirmed it holds the whole run (an acknowledgement past the last step), left
        the graph, or ``peer_timeout_s`` passed: the final status and the last samples
        live only in this process's DDS writers until they are acknowledged."""
        if not self.finished:
            return False
        return (not self.recorder_in_loop or self.recorder_holds_whole_run()
                or now_s - self.ended_wall_s > self.config.peer_timeout_s
                or not recorder_connected())

    def recorder_holds_whole_run(self) -> bool:
        """The recorder in the window acknowledged the stamp past the last step (it does so
        once it holds every message of the run, the final status included)."""
        return self.recorder_in_loop and self.last_recorder_ack_step >= self.counters['steps']

    def status_values(self, now_s: float) -> dict:
        values = dict(self.counters)
        values['final_step'] = self.final_step
        values['recorder_in_window'] = int(self.recorder_in_loop)
        values['period_ns'] = self.period_ns
        values['sim_time_s'] = self.step * self.period_s
        if self.stepping_started_wall_s is not None:
            values['stepping_wall_s'] = now_s - self.stepping_started_wall_s
            values['startup_wall_s'] = self.stepping_started_wall_s - self.created_wall_s
        for name, count in self.output.published.items():
            values[f'published:{name}'] = count
        return values

    def publish_status(self, level: int, message: str, state: str, now_s: float,
                       lost: str = '') -> None:
        values = {'state': state, **self.status_values(now_s)}
        if lost:
            values['lost_peer'] = lost
        self.output.status(level, message, values)

    def end_run(self, level: int, reason: str, now_s: float, state: str | None = None,
                lost: str = '') -> None:
        """Finish (OK), abort (ERROR) or interrupt the run once; later calls do nothing."""
        if self.finished:
            return
        self.finished = True
        self.end_reason = reason
        self.ended_wall_s = now_s
        self.exit_code = EXIT_OK if level == OK else EXIT_FAILED
        if state is None:
            state = RUN_FINISHED if level == OK else RUN_ABORTED
        self.publish_status(level, reason, state, now_s, lost)
        summary = ' '.join(f'{key}={format_value(value)}'
                           for key, value in self.status_values(now_s).items())
        self.output.log(level, f'run {"finished" if level == OK else "aborted"}: {reason} | '
                               f'{summary}')

    def interrupt(self, reason: str, now_s: float) -> None:
        """A signal or shutdown before the end: state interrupted, exit code 1."""
        self.end_run(WARN, reason, now_s, RUN_INTERRUPTED)
