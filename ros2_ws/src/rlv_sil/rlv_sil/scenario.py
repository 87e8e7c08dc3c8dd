"""Scenario files: one YAML naming guidance, plant injections, controller, rates.

A scenario is resolved into one ROS parameter file per node; command-line
options override the scenario's values. No rclpy import.

The torque limit is one setting: the plant's (``plant.torque_limit_mode`` /
``plant.torque_limit_Nm``, defaults from ``rlv_common.reference_vehicle``) is
what the actuator applies and, unless the scenario names a different
``law_torque_limit_Nm``, what a saturation-aware law designs for.
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from rlv_analysis.run_layout import bag_directory
from rlv_common import protocol, reference_vehicle
from rlv_common.params import ConfigurationError

SCENARIO_KEYS = {'name', 'description', 'duration_s', 'control_rate_hz', 'mode', 'guidance',
                 'controller', 'plant', 'controller_gains', 'realtime_factor',
                 'law_torque_limit_Nm', 'guidance_lead_steps'}
MODES = ('lockstep', 'realtime')
MAX_GUIDANCE_LEAD_STEPS = protocol.CONTROL_LOOP_DEPTH // 4    # the guidance node's own bound
# The law's design bound when the plant applies no limit: the top of the law's
# parameter range, i.e. the law never sees its command as saturated.
UNLIMITED_LAW_BOUND_NM = 1.0e9
# The validated range of each numeric top-level key.
NUMBER_RANGES = {'duration_s': (0.0, 1.0e5), 'control_rate_hz': (1.0, 10000.0),
                 'realtime_factor': (0.01, 100.0),
                 'law_torque_limit_Nm': (1.0, UNLIMITED_LAW_BOUND_NM)}


def controllers() -> tuple[str, ...]:
    """The registered control laws (rlv_controller.laws is the one registry)."""
    from rlv_controller.laws import law_names
    return tuple(law_names())


@dataclass
class Scenario:
    name: str
    description: str
    duration_s: float
    control_rate_hz: float
    mode: str
    guidance: str
    controller: str
    realtime_factor: float = 1.0
    law_torque_limit_Nm: float | None = None     # None: the law designs for the plant's limit
    guidance_lead_steps: int | None = None      # None: the guidance node's command_lead_steps
    plant: dict = field(default_factory=dict)
    controller_gains: dict = field(default_factory=dict)
    source: str = ''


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
            data = yaml.safe_load(handle)
    except yaml.YAMLError as error:
        raise ConfigurationError(f'{path}: not valid YAML ({error})'.replace('\n', ' ')) from None
    if not isinstance(data, dict):
        raise ConfigurationError(f'{path}: a scenario must be a YAML mapping')
    unknown = sorted(set(data) - SCENARIO_KEYS)
    if unknown:
        raise ConfigurationError(f'{path}: unknown scenario key(s) {unknown}; '
                                 f'known: {sorted(SCENARIO_KEYS)}')
    defaults = {'name': os.path.splitext(os.path.basename(path))[0], 'description': '',
                'duration_s': 20.0, 'control_rate_hz': 100.0, 'mode': 'lockstep',
                'guidance': 'reference', 'controller': 'cabftsmc', 'realtime_factor': 1.0}
    merged = {**defaults, **data}
    for key in ('plant', 'controller_gains'):
        merged[key] = merged.get(key) or {}
        if not isinstance(merged[key], dict):
            raise ConfigurationError(f'{path}: {key} must be a mapping of parameters')
    scenario = Scenario(source=path, **merged)
    validate(scenario, path)
    return scenario


def validate(scenario: Scenario, where: str) -> None:
    def number(key):
        low, high = NUMBER_RANGES[key]
        value = getattr(scenario, key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                value) or not low <= value <= high:
            raise ConfigurationError(f'{where}: {key} must be a number in [{low}, {high}], '
                                     f'got {value!r}')
        setattr(scenario, key, float(value))
    for key in ('duration_s', 'control_rate_hz', 'realtime_factor'):
        number(key)
    if scenario.law_torque_limit_Nm is not None:
        number('law_torque_limit_Nm')
    lead = scenario.guidance_lead_steps
    if lead is not None and (isinstance(lead, bool) or not isinstance(lead, int)
                             or not 0 <= lead <= MAX_GUIDANCE_LEAD_STEPS):
        raise ConfigurationError(f'{where}: guidance_lead_steps must be an integer in '
                                 f'[0, {MAX_GUIDANCE_LEAD_STEPS}], got {lead!r}')
    if 'torque_limit_Nm' in scenario.controller_gains:
        raise ConfigurationError(f"{where}: controller_gains.torque_limit_Nm: the law's design "
                                 f"bound follows the plant's limit; set law_torque_limit_Nm to "
                                 f"make it differ on purpose")
    if scenario.mode not in MODES:
        raise ConfigurationError(f'{where}: mode must be one of {", ".join(MODES)}, '
                                 f'got {scenario.mode!r}')
    if scenario.controller not in controllers():
        raise ConfigurationError(f'{where}: controller must be one of {", ".join(controllers())}, '
                                 f'got {scenario.controller!r}')


def apply_overrides(scenario: Scenario, controller=None, guidance=None, duration_s=None,
                    rate_hz=None, torque_limit=None, mode=None, law_torque_limit=None,
                    plant=None, controller_gains=None) -> Scenario:
    """Command-line options (and derived runs' overrides) win over the scenario file.

    ``plant`` / ``controller_gains`` are merged over the scenario's own;
    ``law_torque_limit`` is a number of N m or 'plant' (follow the plant again).
    """
    result = copy.deepcopy(scenario)
    result.plant.update(plant or {})
    result.controller_gains.update(controller_gains or {})
    if law_torque_limit == 'plant':
        result.law_torque_limit_Nm = None
    elif law_torque_limit is not None:
        result.law_torque_limit_Nm = law_torque_limit
    for attribute, value in (('controller', controller), ('guidance', guidance),
                             ('duration_s', duration_s), ('control_rate_hz', rate_hz),
                             ('mode', mode)):
        if value is not None:
            setattr(result, attribute, value)
    if torque_limit is not None:
        if torque_limit == 'none':
            result.plant['torque_limit_mode'] = 'none'
        else:
            result.plant['torque_limit_mode'] = 'symmetric'
            result.plant['torque_limit_Nm'] = [float(torque_limit)] * 3
    validate(result, 'command line')
    return result


def _upper_limits_Nm(plant: dict) -> list[float]:
    return [float(value) for value in plant.get(
        'torque_limit_Nm', [reference_vehicle.TORQUE_LIMIT_NM] * 3)]


def torque_limit_of(scenario: Scenario, plant_defaults: dict) -> list[float] | None:
    """The per-axis upper limit the plant will apply (None when unlimited)."""
    plant = {**plant_defaults, **scenario.plant}
    if plant.get('torque_limit_mode', 'symmetric') == 'none':
        return None
    return _upper_limits_Nm(plant)


def plant_design_bound_Nm(plant: dict) -> float:
    """The largest |u| the plant applies on every axis in both directions."""
    mode = plant.get('torque_limit_mode', 'symmetric')
    if mode == 'none':
        return UNLIMITED_LAW_BOUND_NM
    upper = _upper_limits_Nm(plant)
    if mode == 'symmetric':
        return min(upper)
    lower = [float(value) for value in plant.get('torque_limit_lower_Nm',
                                                 [-value for value in upper])]
    return min(min(upper), min(-value for value in lower))


def law_design_bound_Nm(scenario: Scenario, plant_defaults: dict) -> tuple[float, bool]:
    """(the bound the law designs for, whether it differs from the plant's on purpose)."""
    plant_bound = plant_design_bound_Nm({**plant_defaults, **scenario.plant})
    if scenario.law_torque_limit_Nm is None:
        return plant_bound, False
    return float(scenario.law_torque_limit_Nm), scenario.law_torque_limit_Nm != plant_bound


def read_params_file(path: str, *node_names: str) -> dict:
    """``ros__parameters`` of the first of ``node_names`` (or ``/**``) in a params file."""
    try:
        with open(path, encoding='utf-8') as handle:
            data = yaml.safe_load(handle) or {}
    except FileNotFoundError:
        raise ConfigurationError(f'parameter file {path} not found') from None
    except yaml.YAMLError as error:
        raise ConfigurationError(f'{path}: not valid YAML ({error})'.replace('\n', ' ')) from None
    values = dict(data.get('/**', {}).get('ros__parameters', {}))
    for name in node_names:
        if name in data:
            values.update(data[name].get('ros__parameters', {}))
            break
    return values


def law_parameter_names(controller: str) -> set[str]:
    from rlv_controller.laws import law_class
    return set(law_class(controller).PARAMETERS)


def node_parameter_files(scenario: Scenario, run_dir: str, graph_roles) -> dict[str, str]:
    """Write ``params/<node>.yaml`` for every node of the run; return the paths."""
    params_dir = os.path.join(run_dir, 'params')
    os.makedirs(params_dir, exist_ok=True)
    plant = read_params_file(os.path.join(share_dir('rlv_plant'), 'config', 'plant.yaml'),
                             'plant')
    plant.update(scenario.plant)
    if plant.get('torque_limit_mode', 'symmetric') != 'none':
        # The run's parameter file states the limit it flew with, default or not.
        plant.setdefault('torque_limit_Nm', [reference_vehicle.TORQUE_LIMIT_NM] * 3)
    plant.update({'mode': scenario.mode, 'control_rate_hz': scenario.control_rate_hz,
                  'duration_s': scenario.duration_s,
                  'realtime_factor': scenario.realtime_factor,
                  'lockstep_peers': [role for role in graph_roles if role != 'plant']})
    guidance = read_params_file(os.path.join(share_dir('rlv_guidance'), 'config',
                                             'guidance.yaml'), 'guidance')
    guidance.update({'profile_file': scenario.guidance, 'graph_roles': list(graph_roles),
                     'control_rate_hz': scenario.control_rate_hz,
                     'duration_s': scenario.duration_s})
    if scenario.guidance_lead_steps is not None:
        guidance['command_lead_steps'] = scenario.guidance_lead_steps
    gains_file = os.path.join(share_dir('rlv_controller'), 'config',
                              f'{scenario.controller}.yaml')
    controller = read_params_file(gains_file, 'controller') if os.path.isfile(gains_file) else {}
    if 'torque_limit_Nm' in law_parameter_names(scenario.controller):
        # One setting: the law designs for what the plant applies, unless told otherwise.
        controller['torque_limit_Nm'] = law_design_bound_Nm(scenario, plant)[0]
    controller.update(scenario.controller_gains)
    controller.update({'controller': scenario.controller, 'use_sim_time': True,
                       'control_rate_hz': scenario.control_rate_hz,
                       'graph_roles': list(graph_roles)})
    recorder = read_params_file(os.path.join(share_dir('rlv_sil'), 'config', 'recorder.yaml'),
                                'recorder')
    recorder.update({'output_dir': os.path.abspath(bag_directory(run_dir)),
                     'graph_roles': list(graph_roles)})
    files = {}
    for node_name, values in (('plant', plant), ('guidance', guidance),
                              ('controller', controller), ('recorder', recorder)):
        path = os.path.join(params_dir, f'{node_name}.yaml')
        with open(path, 'w', encoding='utf-8') as handle:
            yaml.safe_dump({node_name: {'ros__parameters': values}}, handle, sort_keys=False)
        files[node_name] = path
    return files
