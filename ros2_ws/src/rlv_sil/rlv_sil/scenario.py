"""Scenario files, and a run resolved once from them (no rclpy use of its own).

A scenario names the guidance, the controller and its gains, the plant's
parameters, the run's length and rate. Its keys are one table
(``scenario_parameters``) whose defaults, with the node tables' defaults, are
the reference scenario (Case 2): a scenario file states only what differs.
``resolve_run`` turns a scenario into the run's ``RunSettings``: every node's
parameters, from its table's defaults, the scenario and what the runner owns,
validated once; the runner writes the nodes' parameter files from it.

The torque limit is one setting: the plant's (``plant.torque_limit_mode`` /
``plant.torque_limit_Nm``, meaning: ``rlv_common.torque_limit``) is what the
actuator applies and, unless the scenario names a different
``law_torque_limit_Nm``, what a saturation-aware law designs for.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass

import yaml
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_share_directory,
)
from rlv_recording.run_layout import bag_directory

from rlv_common import owned_paths, protocol, torque_limit
from rlv_common.params import (
    DOUBLE,
    EXECUTOR,
    INTEGER,
    ConfigurationError,
    ParameterSpec,
    table,
    validate_values,
)
from rlv_common.run_settings import RunSettings

GRAPH_ROLES = (protocol.PLANT, protocol.GUIDANCE, protocol.CONTROLLER, protocol.RECORDER)
MAX_GUIDANCE_LEAD_STEPS = protocol.CONTROL_LOOP_DEPTH // 4    # the guidance node's own bound
# The scenario's top-level keys of the plant's table: the runner passes them to every node.
RUN_KEYS = ('duration_s', 'control_rate_hz', 'mode', 'realtime_factor')
# The recorder's keys a scenario may set itself: the live view (rlv_recording.live).
LIVE_KEYS = ('live', 'live_port')
# Node parameters the runner sets from the scenario's own keys and the graph: a scenario's
# plant: or controller_gains: entry for one of them would be void.
RUNNER_OWNED = {'plant': (*RUN_KEYS, 'lockstep_peers', EXECUTOR.name),
                'controller_gains': ('controller', 'control_rate_hz', 'graph_roles',
                                     'torque_limit_Nm', EXECUTOR.name)}


def controllers() -> tuple[str, ...]:
    """The registered control laws (rlv_controller.laws is the one registry)."""
    from rlv_controller.laws import law_names
    return tuple(law_names())


def presets() -> tuple[str, ...]:
    """The laws' gain sets (rlv_controller.laws.PRESETS)."""
    from rlv_controller.laws import PRESETS
    return PRESETS


def scenario_parameters() -> dict[str, ParameterSpec]:
    """The scenario's keys: one table (controller choices are the laws registered now)."""
    from rlv_recording.recorder_parameters import PARAMETERS as RECORDER

    from rlv_controller.laws import DEFAULT_LAW, DEFAULT_PRESET
    from rlv_plant.plant_parameters import PARAMETERS as PLANT
    plant = table(*PLANT)
    recorder = table(*RECORDER)
    return table(
        ParameterSpec('name', '', 'scenario name (default: the file name)'),
        ParameterSpec('description', '', 'what the scenario is, one line'),
        *(plant[key] for key in RUN_KEYS),
        ParameterSpec('guidance', 'reference', 'guidance profile: a shipped name or a CSV path'),
        ParameterSpec('controller', DEFAULT_LAW, 'control law', choices=controllers()),
        ParameterSpec('preset', DEFAULT_PRESET, "the law's gain set: bench (as shipped) or "
                      "paper (every addition of the bench off, docs/design.md section 6, "
                      '"Presets"); controller_gains apply over it', choices=presets()),
        ParameterSpec('ablate', '', "the law's own elements taken out, comma-separated (its "
                      "ABLATIONS, e.g. 'terminal,adaptive' for cabftsmc; docs/baselines.md); "
                      'over the preset, under controller_gains'),
        ParameterSpec('controller_command', '', 'an external controller under test, started '
                      'in place of ours: a command line split as a shell would (no shell), '
                      'given --ros-args -p use_sim_time:=true; it speaks docs/interface.md'),
        ParameterSpec('law_torque_limit_Nm', None, "the bound a saturation-aware law designs "
                      "for, when it must differ from the plant's limit on purpose (default: "
                      "the plant's)", kind=DOUBLE, minimum=1.0,
                      maximum=torque_limit.UNLIMITED_LAW_BOUND_NM),
        ParameterSpec('guidance_lead_steps', None, "the guidance node's command_lead_steps "
                      '(default: its own)', kind=INTEGER, minimum=0,
                      maximum=MAX_GUIDANCE_LEAD_STEPS),
        ParameterSpec('plant', {}, 'plant parameters over their defaults '
                      '(rlv_plant/plant_parameters.py)'),
        ParameterSpec('controller_gains', {}, "the controller's parameters over their "
                      "defaults: the law's gains (its PARAMETERS) and the node's own "
                      "(nominal_inertia_kgm2, publish_diagnostics)"),
        *(recorder[key] for key in LIVE_KEYS),
        EXECUTOR,
    )


MODES = protocol.MODES


@dataclass
class Scenario:
    name: str
    description: str
    duration_s: float
    control_rate_hz: float
    mode: str
    realtime_factor: float
    guidance: str
    controller: str
    preset: str                            # the law's gain set (rlv_controller.laws.PRESETS)
    ablate: str                            # the law's ablations, 'a,b' ('' none)
    law_torque_limit_Nm: float | None      # None: the law designs for the plant's limit
    guidance_lead_steps: int | None        # None: the guidance node's command_lead_steps
    plant: dict
    controller_gains: dict
    executor: str                          # every node process's executor
    controller_command: str = ''           # '': our controller_node flies the law
    live: bool = False                     # the recorder serves the run to Foxglove
    live_port: int = 8765
    source: str = ''

    def document(self) -> dict:
        """A scenario file's content: ``load_scenario`` of it gives back this scenario."""
        return {key: copy.deepcopy(getattr(self, key)) for key in scenario_parameters()
                if getattr(self, key) is not None}


def validate(values: dict, where: str) -> Scenario:
    """A scenario from key -> value (missing keys take the table's defaults), checked."""
    rows = scenario_parameters()
    unknown = sorted(set(values) - set(rows) - {'source'})
    if unknown:
        raise ConfigurationError(f'{where}: unknown scenario key(s) {unknown}; '
                                 f'known: {sorted(rows)}')
    checked = validate_values(rows, {key: value for key, value in values.items()
                                     if key != 'source'}, where)
    if checked['controller_command'] and checked['controller_gains']:
        raise ConfigurationError(f'{where}: controller_gains: an external controller '
                                 f'(controller_command) takes no gains of ours')
    if checked['controller_command'] and checked['preset'] != rows['preset'].default:
        raise ConfigurationError(f"{where}: preset {checked['preset']!r}: an external "
                                 f'controller (controller_command) takes no preset of ours')
    try:
        if checked['name']:
            owned_paths.component(checked['name'], 'name')     # runs/<name>-<timestamp>
    except owned_paths.PathRefused as error:
        raise ConfigurationError(f'{where}: {error}') from None
    if checked['ablate']:
        if checked['controller_command']:
            raise ConfigurationError(f'{where}: ablate: an external controller '
                                     f'(controller_command) takes no ablation of ours')
        from rlv_controller.laws import law_class
        from rlv_controller.laws.base import ablation_list
        try:
            law_class(checked['controller']).ablation_gains(checked['ablate'])
        except ValueError as error:
            raise ConfigurationError(f'{where}: ablate: {error}') from None
        checked['ablate'] = ','.join(ablation_list(checked['ablate']))
    for section, owned in RUNNER_OWNED.items():
        for key in owned:
            if key in checked[section]:
                raise ConfigurationError(
                    f"{where}: {section}.{key}: set by the runner from the scenario's own "
                    f"keys" + ("; set law_torque_limit_Nm to make the law's bound differ on "
                               "purpose" if key == 'torque_limit_Nm' else ''))
    return Scenario(source=values.get('source', ''), **checked)


def share_dir(package: str) -> str:
    try:
        return get_package_share_directory(package)
    except PackageNotFoundError:
        raise ConfigurationError(f'package {package} is not installed; run scripts/bootstrap.sh '
                                 f'and source scripts/env.sh') from None


def shipped_scenarios() -> list[str]:
    directory = os.path.join(share_dir('rlv_sil'), 'scenarios')
    return sorted(name[:-5] for name in os.listdir(directory) if name.endswith('.yaml'))


def scenario_path(name_or_file: str) -> str:
    if name_or_file.endswith(('.yaml', '.yml')) or os.sep in name_or_file:
        if not os.path.isfile(name_or_file):
            raise ConfigurationError(f'scenario file {name_or_file} not found')
        return name_or_file
    path = os.path.join(share_dir('rlv_sil'), 'scenarios', f'{name_or_file}.yaml')
    if not os.path.isfile(path):
        raise ConfigurationError(f'unknown scenario {name_or_file!r}; shipped: '
                                 f'{", ".join(shipped_scenarios())} (or give a .yaml path)')
    return path


def load_scenario(name_or_file: str) -> Scenario:
    path = scenario_path(name_or_file)
    try:
        with open(path, encoding='utf-8') as handle:
            data = yaml.load(handle, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
    except yaml.YAMLError as error:
        raise ConfigurationError(f'{path}: not valid YAML ({error})'.replace('\n', ' ')) from None
    except UnicodeDecodeError as error:
        raise ConfigurationError(f'{path}: not UTF-8 text (byte {error.start})') from None
    if not isinstance(data, dict):
        raise ConfigurationError(f'{path}: a scenario must be a YAML mapping')
    data = {key: ({} if key in ('plant', 'controller_gains') and value is None else value)
            for key, value in data.items()}
    data.setdefault('name', os.path.splitext(os.path.basename(path))[0])
    return validate({**data, 'source': path}, path)


def apply_overrides(scenario: Scenario, controller=None, guidance=None, duration_s=None,
                    rate_hz=None, torque_limit=None, mode=None, law_torque_limit=None,
                    plant=None, controller_gains=None, controller_command=None, live=None,
                    live_port=None, preset=None, ablate=None) -> Scenario:
    """Command-line options (and derived runs' overrides) win over the scenario file.

    ``plant`` / ``controller_gains`` are merged over the scenario's own;
    ``torque_limit`` is a number of N m (symmetric) or 'none';
    ``law_torque_limit`` is a number of N m or 'plant' (follow the plant again).
    """
    values = {key: copy.deepcopy(getattr(scenario, key))
              for key in (*scenario_parameters(), 'source')}
    values['plant'].update(plant or {})
    values['controller_gains'].update(controller_gains or {})
    if law_torque_limit == 'plant':
        values['law_torque_limit_Nm'] = None
    elif law_torque_limit is not None:
        values['law_torque_limit_Nm'] = law_torque_limit
    for key, value in (('controller', controller), ('guidance', guidance),
                       ('duration_s', duration_s), ('control_rate_hz', rate_hz),
                       ('mode', mode), ('controller_command', controller_command),
                       ('preset', preset), ('ablate', ablate),
                       ('live', live), ('live_port', live_port)):
        if value is not None:
            values[key] = value
    if torque_limit is not None:
        if torque_limit == 'none':
            values['plant']['torque_limit_mode'] = 'none'
        else:
            values['plant']['torque_limit_mode'] = 'symmetric'
            values['plant']['torque_limit_Nm'] = [float(torque_limit)] * 3
    return validate(values, 'command line')


def node_tables(controller: str) -> dict[str, dict[str, ParameterSpec]]:
    """Every node's parameter table: each package's ``*_parameters`` module, which imports
    no rclpy (the node declares the same table)."""
    from rlv_recording.recorder_parameters import PARAMETERS as RECORDER

    from rlv_controller.controller_parameters import node_parameters
    from rlv_controller.laws import law_class
    from rlv_guidance.guidance_parameters import PARAMETERS as GUIDANCE
    from rlv_plant.plant_parameters import PARAMETERS as PLANT
    try:
        law = law_class(controller)
    except ValueError as error:
        raise ConfigurationError(str(error)) from None
    return {protocol.PLANT: table(*PLANT), protocol.GUIDANCE: table(*GUIDANCE),
            protocol.CONTROLLER: table(*node_parameters(), *law.PARAMETERS.values()),
            protocol.RECORDER: table(*RECORDER)}


def resolve_run(scenario: Scenario, run_dir: str, graph_roles=GRAPH_ROLES,
                recorder: dict | None = None) -> RunSettings:
    """Every node's parameters for ``scenario`` in ``run_dir``: defaults, the scenario,
    what the runner owns; validated here, once (ConfigurationError naming the key).
    ``recorder``: the recorder's parameters over its defaults and the run's bag directory
    (``--recorder-param``; ``output_dir`` puts the bag elsewhere, e.g. on its own volume)."""
    from rlv_controller.laws import law_class, validate_params
    external = bool(scenario.controller_command)
    if external:
        command_words(scenario.controller_command)     # a command that cannot start: now
    tables = node_tables(scenario.controller)
    run = {key: getattr(scenario, key) for key in RUN_KEYS}
    plant = validate_values(tables[protocol.PLANT], {
        **scenario.plant, **run, EXECUTOR.name: scenario.executor,
        'lockstep_peers': [role for role in graph_roles if role != protocol.PLANT]}, 'plant')
    try:
        limits = torque_limit.of_plant(plant)
        # What only the stages can judge (an excitation window past the run's end, a grid
        # the period cannot hold): refused now, before any node starts.
        from rlv_plant import non_ideal
        non_ideal.build(plant, 1.0 / plant['control_rate_hz'])
    except ValueError as error:
        raise ConfigurationError(f'plant: {error}') from None
    law_bound = torque_limit.law_design_bound(limits, scenario.law_torque_limit_Nm)
    law = law_class(scenario.controller)
    controller_values = {**law.preset_gains(scenario.preset),
                         **law.ablation_gains(scenario.ablate), **scenario.controller_gains,
                         'controller': scenario.controller,
                         'control_rate_hz': scenario.control_rate_hz}
    if 'torque_limit_Nm' in law.PARAMETERS:
        # One setting: the law designs for what the plant applies, unless told otherwise.
        controller_values['torque_limit_Nm'] = law_bound.bound_Nm
    try:
        validate_params(law, {key: value for key, value in controller_values.items()
                              if key in law.PARAMETERS})     # the law's consistency rules
    except ValueError as error:
        raise ConfigurationError(f'controller_gains: {error}') from None
    guidance_values = {'profile_file': scenario.guidance,
                       'control_rate_hz': scenario.control_rate_hz,
                       'duration_s': scenario.duration_s}
    if scenario.guidance_lead_steps is not None:
        guidance_values['command_lead_steps'] = scenario.guidance_lead_steps
    nodes = {protocol.PLANT: plant}
    for role, values in ((protocol.GUIDANCE, guidance_values),
                         *(() if external else ((protocol.CONTROLLER, controller_values),)),
                         (protocol.RECORDER, {'output_dir': os.path.abspath(
                             bag_directory(run_dir)),
                             **{key: getattr(scenario, key) for key in LIVE_KEYS},
                             **(recorder or {})})):
        values = {**values, 'graph_roles': list(graph_roles)}
        if EXECUTOR.name in tables[role]:
            values[EXECUTOR.name] = scenario.executor
        nodes[role] = {**validate_values(tables[role], values, role), 'use_sim_time': True}
    return RunSettings(
        scenario=scenario.name, description=scenario.description,
        controller='external' if external else scenario.controller,
        preset='' if external else scenario.preset, ablate=scenario.ablate,
        mode=scenario.mode,
        control_rate_hz=scenario.control_rate_hz, duration_s=scenario.duration_s,
        realtime_factor=scenario.realtime_factor, guidance=scenario.guidance,
        torque_limits=limits, law_torque_limit_Nm=law_bound.bound_Nm,
        law_torque_limit_differs_from_plant=law_bound.differs_from_plant,
        nodes=nodes, controller_command=scenario.controller_command)


def command_words(command: str) -> list[str]:
    """``controller_command`` split as a shell would (no shell runs it); ConfigurationError
    for an empty command or a program that is not found."""
    import shlex
    import shutil
    try:
        words = shlex.split(command)
    except ValueError as error:
        raise ConfigurationError(f'controller_command: cannot split {command!r} ({error})'
                                 ) from None
    if not words:
        raise ConfigurationError('controller_command: empty')
    if shutil.which(words[0]) is None:
        raise ConfigurationError(f'controller_command: {words[0]!r} is not an executable '
                                 f'program (not found on PATH, or not executable)')
    return words


def write_parameter_files(settings: RunSettings, run_dir: str) -> dict[str, str]:
    """``params/<node>.yaml`` for every node of the run, from its settings; the paths."""
    params_dir = os.path.join(run_dir, 'params')
    os.makedirs(params_dir, exist_ok=True)
    files = {}
    for node_name, values in settings.nodes.items():
        path = os.path.join(params_dir, f'{node_name}.yaml')
        with open(path, 'w', encoding='utf-8') as handle:
            yaml.dump({node_name: {'ros__parameters': values}}, handle, sort_keys=False,
                      Dumper=getattr(yaml, 'CSafeDumper', yaml.SafeDumper))   # libyaml: ~10x
        files[node_name] = path
    return files
