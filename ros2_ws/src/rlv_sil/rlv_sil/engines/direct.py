"""The direct engine (model-in-the-loop): the graph's work in one Python loop, no ROS graph.

The stepping rules are the plant node's own ``rlv_plant.stepper.LockstepStepper`` (the same
class, not a copy: torque validation, limits, drops, the order of operations); this module
implements its ``PlantOutput`` as the plant node does, and where the node would publish it
calls what the guidance and the controller nodes do with the message: the profile's command
of the stamp (``GuidanceNode.publish_command``), the law's step on the state and command
stamped t_k (``ControllerNode.compute``). Every value crosses the same float64 conversions
as a CDR message, so the state digest equals the graph's (tests/graph/test_direct_engine.py).

What the graph would record goes to a ``DirectRecording``: in memory (the series the
metrics and the digest are computed from, the message counts) and, with ``record``, to an
MCAP written by the recorder's ``BagWriter``, so reports, compare and Foxglove read a direct
run as they read a graph run. What cannot be identical is refused with one line: realtime
mode (wall-clock deadlines), an external controller process, ``--composed``, a guidance
replayed from a bag. Reached through ``rlv_sil.engines.run(settings, run_dir,
engine='direct')``; ``fly`` and ``simulate`` are its in-memory loops (law studies).
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np
from rlv_recording.bag_format import contract_qos_map
from rlv_recording.bag_writer import DEFAULT_CHUNK_SIZE_BYTES, BagWriter
from rlv_recording.message_definitions import type_description_hash
from rlv_recording.run_layout import RunDataError

from rlv_analysis import run_summary
from rlv_analysis.run_data import series_from
from rlv_common import contract, status_file
from rlv_common.exit_codes import EXIT_INTERRUPTED, EXIT_OK
from rlv_common.lockstep import period_ns_from_rate
from rlv_common.params import ConfigurationError, validate_values
from rlv_common.run_settings import RunSettings
from rlv_controller.laws import law_class, law_names, make_law
from rlv_controller.laws.kernel_law import KernelLaw
from rlv_controller.laws.law_kernel import OUTPUTS as KERNEL_OUTPUTS
from rlv_guidance.command_profile import ProfileError, load_profile, resolve_profile_path
from rlv_plant import plant_messages
from rlv_plant.plant_model import InvalidStateError
from rlv_plant.plant_parameters import build_plant_model
from rlv_plant.stepper import ERROR, OK, LockstepStepper, StepperConfig
from rlv_sil import scenario as scenarios
from rlv_sil.engines.options import RunOptions
from rlv_sil.outcome import (
    FAILURE_INFRASTRUCTURE,
    RunOutcome,
    conclude,
    describe_exit,
    plant_failure_kind,
    run_timing,
)
from rlv_sil.scenario import write_parameter_files

ENGINE_LOG = 'direct.log'
# (diagnostic, its offset in a kernel law's flat output)
KERNEL_DIAGNOSTICS = tuple((name, 3 * index) for index, name in enumerate(KERNEL_OUTPUTS)
                           if name in contract.CONTROLLER_DIAGNOSTICS)


def load_kernels() -> None:
    """Make a process ready to fly: load the compiled kernels (numba's disk cache, at their
    first call) and the analysis modules, by flying a 0.1 s reference run in memory. A
    campaign worker's first run would otherwise pay it (about 3 s)."""
    for name in law_names():
        law = law_class(name)
        if issubclass(law, KernelLaw):
            law({}, np.eye(3), 0.01, kernel='compiled').step_values(
                (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    reference = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=0.1)
    with tempfile.TemporaryDirectory(prefix='rlv_direct_') as work:
        run_dir = os.path.join(work, 'run')
        run(scenarios.resolve_run(reference, run_dir), run_dir,
            RunOptions(record=False, report=False))


def refusal(settings: RunSettings, options: RunOptions | None = None) -> str | None:
    """Why ``settings`` cannot fly identically in the direct engine (None: it can)."""
    options = options or RunOptions()
    if settings.mode != 'lockstep':
        return (f"mode '{settings.mode}' paces the steps by the wall clock (deadlines, missed "
                f"steps): only lockstep runs are identical in the direct engine")
    if settings.controller_command:
        return ('an external controller (controller_command) is its own process: it flies '
                'in the graph only')
    if settings.nodes[contract.RECORDER].get('live'):
        return ('the live view (--live) is served by the recorder node of the graph; the direct '
                'engine flies faster than anyone watches')
    if options.one_process:
        return '--composed is a way to run the graph; the direct engine has no graph'
    if options.guidance_replay:
        return '--guidance-replay replays bag messages into the graph; the direct engine ' \
               'replays the profile itself'
    return None


_profiles: dict[tuple, object] = {}


def cached_profile(path: str):
    """``load_profile``, read once per file version in this process (a campaign worker
    flies the same guidance file thousands of times)."""
    try:
        stat = os.stat(path)
        key = (os.path.abspath(path), stat.st_mtime_ns, stat.st_size)
    except OSError:
        return load_profile(path)           # its own one-line error
    if key not in _profiles:
        _profiles[key] = load_profile(path)
    return _profiles[key]


class DirectRecording:
    """What the recorder would hold: per topic the stamped values the analysis reads (the
    series), the message counts, the plant's statuses; with ``bag`` every message written
    to it as the recorder writes it (log time = the stamp, or the latest /clock)."""

    SERIES = {topic.name for topic in (contract.ATTITUDE, contract.BODY_RATE,
                                       contract.GUIDANCE_COMMAND, contract.TORQUE_COMMAND,
                                       contract.APPLIED_TORQUE, contract.TRUTH_ATTITUDE,
                                       contract.TRUTH_BODY_RATE, contract.EXCITATION_TORQUE,
                                       *contract.CONTROLLER_DIAGNOSTICS.values())}

    def __init__(self, bag=None):
        self.bag = bag
        self.records = ({topic.name: bag.add_topic(topic.name, topic.type_name)
                         for topic in contract.RECORDED_TOPICS} if bag is not None else {})
        self.stamped: dict[str, dict[int, tuple]] = {name: {} for name in self.SERIES}
        self.counts = {topic.name: 0 for topic in contract.RECORDED_TOPICS}
        self.statuses: list = []
        self.effective: dict[str, dict] = {}     # role -> the values it was built with
        self.sim_now_ns = 0
        self.first_clock_ns: int | None = None

    def clock(self, time_ns: int) -> None:
        if self.first_clock_ns is None:
            self.first_clock_ns = time_ns
        self.sim_now_ns = max(self.sim_now_ns, time_ns)
        self.counts[contract.CLOCK.name] += 1
        if self.bag is not None:
            self._write(contract.CLOCK.name, contract.CLOCK.codec.encode(time_ns), time_ns)

    def vector(self, topic: contract.Topic, time_ns: int, values: tuple) -> None:
        self.counts[topic.name] += 1
        if topic.name in self.stamped:
            self.stamped[topic.name][time_ns] = values
        if self.bag is not None:
            self._write(topic.name, topic.codec.encode(time_ns, *values), time_ns)

    def message(self, topic: contract.Topic, msg) -> None:
        """A message object (NavSatFix, DiagnosticStatus), in the CDR its publisher sends."""
        self.counts[topic.name] += 1
        if topic is contract.PLANT_STATUS:
            self.statuses.append(msg)
        if self.bag is not None:
            self._write(topic.name, topic.message_codec.encode(msg), self.sim_now_ns)

    def _write(self, name: str, data: bytes, log_time_ns: int) -> None:
        self.bag.write(self.records[name], data, log_time_ns, time.time_ns())

    def custom_data(self) -> dict[str, str]:
        data = {'rlv.joined': 'before_start', 'rlv.recording': 'complete',
                'rlv.interface_version': contract.INTERFACE_VERSION, 'rlv.engine': 'direct'}
        if self.first_clock_ns is not None:
            data['rlv.first_clock_ns'] = str(self.first_clock_ns)
        return data


class DirectLoop:
    """The plant's stepper with the guidance and the controller answering in-process.

    Implements ``rlv_plant.stepper.PlantOutput`` as ``PlantNode`` does; ``run`` steps the
    run to its end and returns (exit code, failure or None)."""

    def __init__(self, settings: RunSettings, recording: DirectRecording, log=None,
                 on_progress=None, profile=None):
        plant = settings.nodes[contract.PLANT]
        guidance = settings.nodes[contract.GUIDANCE]
        controller = settings.nodes[contract.CONTROLLER]
        self.recording = recording
        self.log_line = log or (lambda line: None)
        self.on_progress = on_progress
        warnings: list[str] = []
        try:
            # The compiled numerics where they can serve: bit-identical to the pure ones the
            # graph's nodes run by default (tests/unit/test_plant_kernel.py, test_law_kernel.py).
            self.model = build_plant_model({**plant, 'kernel': 'compiled'}, warnings.append)
            period_ns = period_ns_from_rate(plant['control_rate_hz'])
            self.profile = profile or cached_profile(resolve_profile_path(
                guidance['profile_file']))
            law = law_class(controller['controller'])
            gains = validate_values(tuple(law.PARAMETERS.values()),
                                    {key: value for key, value in controller.items()
                                     if key in law.PARAMETERS}, 'controller')
            self.law = make_law(controller['controller'], gains,
                                np.array(controller['nominal_inertia_kgm2']).reshape(3, 3),
                                period_ns_from_rate(controller['control_rate_hz']) * 1e-9,
                                kernel='compiled')
        except InvalidStateError as error:
            raise ConfigurationError(f'plant: initial state: {error}') from None
        except (ValueError, ProfileError) as error:
            raise ConfigurationError(str(error)) from None
        for warning in warnings:
            self.log(ERROR, warning)
        # What the loop was built with, as the nodes write it (status_file).
        self.effective = {contract.PLANT: plant, contract.CONTROLLER: {**controller, **gains}}
        self.publish_diagnostics = controller['publish_diagnostics']
        self.lead_steps = guidance['command_lead_steps']
        self.period_ns = period_ns
        self.published = {topic.name: 0 for topic in contract.PLANT_OUTPUTS}
        self.awaiting: int | None = None          # the stamp of the state just published
        self.commands_sent_to_ns = -period_ns     # the guidance's last stamp sent
        self.commanded: dict[int, tuple] = {}     # the commands the controller holds
        self.measured: tuple = ()                 # the state it was sent last
        self.last_command_ns = round(guidance['duration_s'] * 1e9 / period_ns) * period_ns
        self.timer_driven = False
        # Every step's command at once: numpy's interp gives each element what the
        # guidance node's scalar command_at gives (the back-to-back tests hold it).
        self.commands = [tuple(row) for row in self.profile.commands_at(
            [step * period_ns * 1e-9 for step in range(self.last_command_ns // period_ns + 1)]
        ).tolist()]
        self.stepper = LockstepStepper(self.model, self, StepperConfig.from_values(plant),
                                       period_ns, time.monotonic())

    # ------------------------------------------------------- the loop
    def run(self) -> tuple[int, str | None]:
        stepper = self.stepper
        stepper.wait_for_peers(time.monotonic())
        stepper.start(time.monotonic())
        while not stepper.finished:
            if self.timer_driven:
                stepper.on_timer(time.monotonic())
                continue
            stamp_ns, self.awaiting = self.awaiting, None
            self.guidance_at(stamp_ns)
            try:
                torque = self.controller_at(stamp_ns)
            except Exception as error:  # noqa: BLE001 - a crashed law is the run's result
                reason = f'controller crashed: {type(error).__name__}: {error}'.splitlines()[0]
                self.log(ERROR, reason)
                stepper.peer_died(contract.CONTROLLER, reason, time.monotonic())
                continue
            stepper.on_torque_command(stamp_ns, *torque, time.monotonic())
            # The recording holds the step as it is written: acknowledged at once (this
            # releases a plant that waits for its window, recorder_window_steps 1).
            stepper.on_recorder_ack(stamp_ns, time.monotonic())
        return stepper.exit_code, None if stepper.exit_code == EXIT_OK else stepper.end_reason

    def guidance_at(self, stamp_ns: int) -> None:
        """The guidance node's answer to /clock t_k: the commands of t_k and of the next
        ``command_lead_steps`` steps not sent yet, none past the last step."""
        last = min(stamp_ns + self.lead_steps * self.period_ns, self.last_command_ns)
        first = max(self.commands_sent_to_ns, stamp_ns - self.period_ns) + self.period_ns
        for command_ns in range(first, max(last, stamp_ns) + 1, self.period_ns):
            step = command_ns // self.period_ns
            self.commanded[command_ns] = (self.commands[step] if step < len(self.commands) else
                                          tuple(self.profile.command_at(command_ns * 1e-9)
                                                .tolist()))
            self.recording.vector(contract.GUIDANCE_COMMAND, command_ns,
                                  self.commanded[command_ns])
            self.stepper.on_guidance_command(command_ns)
            self.commands_sent_to_ns = command_ns

    def controller_at(self, stamp_ns: int) -> tuple[float, float, float]:
        """``ControllerNode.compute`` for the state and command stamped ``stamp_ns``."""
        attitude, rate = self.measured
        command = self.commanded.pop(stamp_ns)
        if isinstance(self.law, KernelLaw):
            values = self.law.step_values(attitude, rate, command)
            torque = tuple(values[:3])
            diagnostics = {name: tuple(values[at:at + 3]) for name, at in KERNEL_DIAGNOSTICS}
        else:
            output = self.law.step(np.array(attitude), np.array(rate), np.array(command))
            torque = tuple(np.asarray(output.torque_Nm, dtype=float).tolist())
            diagnostics = {key: tuple(np.asarray(output.diagnostics[key], dtype=float).tolist())
                           for key in contract.CONTROLLER_DIAGNOSTICS}
        self.recording.vector(contract.TORQUE_COMMAND, stamp_ns, torque)
        if self.publish_diagnostics:
            for key, topic in contract.CONTROLLER_DIAGNOSTICS.items():
                self.recording.vector(topic, stamp_ns, diagnostics[key])
        return torque

    # ------------------------------------------------------- PlantOutput
    def start_timer(self, period_s: float) -> None:
        """Lockstep without a controller (a crashed law, policy hold / zero_torque): the
        stepper steps from its timer, here at once."""
        self.timer_driven = True

    def publish_state(self, time_ns: int, measured, trajectory: bool) -> None:
        self.count(contract.CLOCK)
        self.recording.clock(time_ns)
        vectors = plant_messages.state_vectors(self.model, measured)
        for topic, values in vectors:
            self.vector(topic, time_ns, values)
        self.measured = (vectors[0][1], vectors[1][1])     # what the controller is sent
        self.awaiting = time_ns
        if not trajectory:
            return
        self.count(contract.GEODETIC)
        if self.recording.bag is None:
            # A run in memory: the analysis reads none of these values, only their count.
            self.recording.message(contract.GEODETIC, None)
            for topic in (contract.FLIGHT_PATH, contract.AIR_DATA):
                self.count(topic)
                self.recording.counts[topic.name] += 1
            return
        self.recording.message(contract.GEODETIC, plant_messages.geodetic_fix(self.model,
                                                                              time_ns))
        for topic, values in plant_messages.trajectory_vectors(self.model):
            self.vector(topic, time_ns, values)

    def publish_step_torques(self, time_ns: int, applied: np.ndarray,
                             disturbance: np.ndarray) -> None:
        for topic, values in plant_messages.step_torque_vectors(self.model, applied,
                                                                     disturbance):
            self.vector(topic, time_ns, values)

    def vector(self, topic: contract.Topic, time_ns: int, values: tuple) -> None:
        self.published[topic.name] += 1
        self.recording.vector(topic, time_ns, values)

    def count(self, topic: contract.Topic) -> None:
        self.published[topic.name] += 1

    def status(self, level: int, message: str, values: dict) -> None:
        self.recording.message(contract.PLANT_STATUS, plant_messages.status_message(
            level, message, values, hardware_id='direct'))

    def log(self, level: int, text: str) -> None:
        self.log_line(f'[{"INFO" if level == OK else "ERROR"}] {text}')

    def progress(self, sim_time_s: float, final_time_s: float, stepping_wall_s: float,
                 rtf: float, recorder_lag_steps: int) -> None:
        if self.on_progress is not None:
            self.on_progress({'sim_time_s': sim_time_s, 'final_time_s': final_time_s,
                              'stepping_wall_s': stepping_wall_s, 'rtf': rtf})


def fly(settings: RunSettings, bag_dir: str | None = None, log=None, on_progress=None,
        compression: str = 'none', chunk_size_bytes: int | None = None, profile=None):
    """Fly resolved ``settings`` in the direct engine; (exit code, failure, recording).

    ``bag_dir``: write the recording there as an MCAP bag (None: in memory only).
    ``profile``: a ``GuidanceProfile`` in place of the guidance's file (law studies).
    KeyboardInterrupt from ``on_progress`` interrupts the run (the bag is still closed)."""
    bag = None
    if bag_dir is not None:
        qos_by_name = {topic.name: topic.qos for topic in contract.RECORDED_TOPICS}
        bag = BagWriter(bag_dir, lambda name, type_name: (
            [contract_qos_map(qos_by_name[name])], type_description_hash(type_name)),
            os.environ.get('ROS_DISTRO') or 'jazzy',
            chunk_size_bytes or DEFAULT_CHUNK_SIZE_BYTES, compression)
    recording = DirectRecording(bag)
    try:
        loop = DirectLoop(settings, recording, log, on_progress, profile)
        recording.effective = loop.effective
        try:
            code, failure = loop.run()
        except KeyboardInterrupt:
            loop.stepper.interrupt('interrupted', time.monotonic())
            code, failure = EXIT_INTERRUPTED, 'interrupted by Ctrl-C (or SIGTERM)'
    finally:
        if bag is not None:
            bag.close(recording.custom_data())
    return code, failure, recording


def run(settings: RunSettings, run_dir: str, options: RunOptions) -> RunOutcome:
    """A run of resolved ``settings`` in the direct engine: the same run directory as the
    graph's (settings.json, params/, summary.json with the same metrics and digest, the
    MCAP of the recorder's writer, logs/direct.log) and the same ``RunOutcome``.
    ``options.record`` False keeps the recording in memory (no MCAP, no report): the
    summary and the series are computed from it by the same code. ConfigurationError for
    what the engine refuses."""
    reason = refusal(settings, options)
    if reason is not None:
        raise ConfigurationError(f'--engine direct: {reason}')
    os.makedirs(os.path.join(run_dir, 'logs'), exist_ok=True)
    settings.write(run_dir)
    write_parameter_files(settings, run_dir)
    recorder = settings.nodes[contract.RECORDER]
    started = time.monotonic()
    with open(os.path.join(run_dir, 'logs', ENGINE_LOG), 'w', encoding='utf-8') as engine_log:
        code, failure, recording = fly(
            settings, recorder['output_dir'] if options.record else None,
            lambda line: print(line, file=engine_log), options.on_progress,
            recorder['compression'], recorder['chunk_size_bytes'])
    wall_s = time.monotonic() - started
    for role, values in recording.effective.items():
        status_file.update_in(os.path.join(run_dir, 'status'), role,
                              **{status_file.EFFECTIVE_PARAMETERS: values})
    kind = None
    if failure is not None:
        failure = f'plant exited with {describe_exit(code)}: {failure}'
        kind = plant_failure_kind(code, {'message': recording.statuses[-1].message})
    summary = series = None
    try:
        series = series_from(recording.stamped, run_dir)
        summary = run_summary.summarise(run_dir, settings, series, recording.statuses,
                                        run_timing(recording.statuses, wall_s),
                                        engine='direct',
                                        recorded=None if options.record else recording.counts)
    except RunDataError as error:
        if failure is None:
            failure, kind = f'cannot summarise the run: {error}', FAILURE_INFRASTRUCTURE
    return conclude(run_dir, settings, failure, kind, code == EXIT_INTERRUPTED, wall_s,
                    summary, series, report=options.report and options.record,
                    on_summary=options.on_summary, log=options.log)


def simulate(law_name: str, limit_Nm: float | None = None, period_s: float = 0.01,
             duration_s: float = 20.0, nominal: bool = False, params: dict | None = None,
             profile=None, translational: bool | None = None) -> dict:
    """``law_name`` (gains ``params`` over its defaults) on the reference scenario's plant,
    in memory: the law tests' and the law study's closed loop.

    ``limit_Nm``: symmetric plant torque limit (None: unlimited); the law designs for its
    own ``torque_limit_Nm`` (its default, or ``params``), not for the plant's. ``nominal``:
    the controller's own model - J = J0, no disturbance, no trajectory coupling;
    ``translational`` overrides the coupling alone. ``profile``: a ``GuidanceProfile`` in
    place of the reference one. Returns the time histories (the true state), the law's
    diagnostics and ``completed`` (False: the run ended early, e.g. an invalid state)."""
    params = dict(params or {})
    plant: dict = {}
    if nominal:
        plant.update(inertia_error_scale=0.0, disturbance_model='none',
                     translational_dynamics=False)
    if translational is not None:
        plant['translational_dynamics'] = translational
    law = law_class(law_name)
    law_bound = None
    if 'torque_limit_Nm' in law.PARAMETERS:
        law_bound = float(params.pop('torque_limit_Nm',
                                     law.PARAMETERS['torque_limit_Nm'].default))
    scenario = scenarios.apply_overrides(
        scenarios.load_scenario('case2'), controller=law_name, duration_s=duration_s,
        rate_hz=1.0 / period_s, torque_limit='none' if limit_Nm is None else limit_Nm,
        law_torque_limit=law_bound, plant=plant, controller_gains=params)
    settings = scenarios.resolve_run(scenario, '', scenarios.GRAPH_ROLES)
    code, _, recording = fly(settings, profile=profile)
    series = series_from(recording.stamped, f'{law_name} closed loop')
    stamps = sorted(recording.stamped[contract.APPLIED_TORQUE.name])[:series.time_s.size]
    return {'t': series.time_s, 'attitude': series.attitude_rad,
            'rate': series.body_rate_radps, 'command': series.command_rad,
            'torque': series.torque_command_Nm, 'applied': series.applied_torque_Nm,
            'diag': {key: np.array([recording.stamped[topic.name][stamp] for stamp in stamps])
                     for key, topic in contract.CONTROLLER_DIAGNOSTICS.items()},
            'completed': code == EXIT_OK, 'period_s': period_s, 'duration_s': duration_s}
