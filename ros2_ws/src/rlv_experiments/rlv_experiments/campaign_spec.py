"""Campaign specs: parsing and validation of Monte Carlo dispersions and criteria.

A spec names a base scenario, overrides of its keys, dispersions keyed by
the scenario's own key paths (``duration_s``, ``plant.<parameter>``,
``controller_gains.<parameter>``) and per-run criteria; docs/campaigns.md
describes the format. Everything is checked before any run: a bad spec
raises ``ConfigurationError`` with one line naming the key. No rclpy, no
Dask.

Sampling (``campaign_sampling``) is part of the check: a spec whose draws leave a key's
range is a bad spec, found here.
"""

from __future__ import annotations

import copy
import math
import os
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np
import yaml

from rlv_analysis import criteria as run_criteria
from rlv_common import yaml_documents
from rlv_common.params import (
    DOUBLE_ARRAY,
    ConfigurationError,
    ParameterSpec,
    validate_value,
)
from rlv_controller.laws import law_class, validate_params
from rlv_experiments.campaign_sampling import sample
from rlv_sil import scenario as scenarios

SPEC_KEYS = ('name', 'description', 'base', 'runs', 'seed', 'sampling', 'dispersions',
             'criteria', 'keep_recordings')
SAMPLINGS = ('random', 'latin_hypercube', 'sobol')
KEEP_RECORDINGS = ('all', 'failed')
DISTRIBUTIONS = ('uniform', 'normal', 'truncated_normal', 'log_uniform', 'choice')
MAX_RUNS = 100_000
# Scenario keys a campaign cannot set: it names its runs itself.
NOT_SETTABLE = ('name', 'description', 'plant', 'controller_gains')


@dataclass(frozen=True)
class Key:
    """A scenario key path (``duration_s``, ``plant.<name>``, ``controller_gains.<name>``):
    its row of the bench's one schema, named by the path; ``check`` validates a value
    (its row, and a law's consistency rules) and returns it normalised."""

    spec: ParameterSpec
    check: Callable[[Any], Any]

    @property
    def length(self) -> int | None:
        return self.spec.length if self.spec.type == DOUBLE_ARRAY else None


@dataclass(frozen=True)
class Dispersion:
    path: str
    kind: str                  # one of DISTRIBUTIONS
    arguments: dict
    key: Key
    shared: bool = False       # one draw for every element of a vector

    @property
    def dimensions(self) -> int:
        if self.kind == 'choice' or self.shared or self.key.length is None:
            return 1
        return self.key.length


@dataclass
class CampaignSpec:
    name: str
    base: scenarios.Scenario
    runs: int
    seed: int
    sampling: str
    dispersions: list[Dispersion]
    criteria: dict
    keep_recordings: str = 'all'
    description: str = ''
    source: str = ''
    raw: dict = field(default_factory=dict)

    def columns(self, distinct: bool = False) -> list[str]:
        """The results-table column of every sampled value (one per vector element);
        ``distinct``: only the first element of a shared vector (the others equal it)."""
        names = []
        for dispersion in self.dispersions:
            if dispersion.key.length is None:
                names.append(dispersion.path)
            else:
                count = 1 if distinct and dispersion.dimensions == 1 else dispersion.key.length
                names += [f'{dispersion.path}[{i}]' for i in range(count)]
        return names


def _key(path: str, spec: ParameterSpec, extra_check=None) -> Key:
    row = replace(spec, name=path)

    def check(value):
        try:
            value = validate_value(row, value)
        except ConfigurationError as error:
            raise ConfigurationError(f'{path}: {str(error).split(": ", 1)[1]}') from None
        return extra_check(value) if extra_check is not None else value
    return Key(row, check)


def key_type(path: str, controller: str) -> Key:
    """The row of a scenario key path; ConfigurationError naming it if it does not exist."""
    top_level = {name: spec for name, spec in scenarios.scenario_parameters().items()
                 if name not in NOT_SETTABLE}
    if path in top_level:
        return _key(path, top_level[path])
    section, _, name = path.partition('.')
    if section in ('plant', 'controller_gains') and name:
        if name in scenarios.RUNNER_OWNED[section]:
            raise ConfigurationError(f'{path}: set by the runner from the scenario; use the '
                                     f'top-level key instead')
        rows = scenarios.node_tables(controller)['plant' if section == 'plant'
                                                 else 'controller']
        if name not in rows or name in ('graph_roles', 'use_sim_time'):
            known = sorted(set(rows) - set(scenarios.RUNNER_OWNED[section]))
            raise ConfigurationError(f'{path}: unknown parameter of the '
                                     f'{"plant" if section == "plant" else controller}; '
                                     f'known: {", ".join(known)}')
        if section == 'plant' or name not in law_parameters(controller):
            return _key(path, rows[name])

        def law_check(value):
            try:
                validate_params(law_class(controller), {name: value})
            except ValueError as error:
                raise ConfigurationError(f'{path}: {error}') from None
            return value
        return _key(path, rows[name], law_check)
    raise ConfigurationError(f'{path}: unknown key path; use a top-level scenario key '
                             f'({", ".join(top_level)}), plant.<parameter> '
                             f'or controller_gains.<parameter>')


def law_parameters(controller: str) -> set[str]:
    return set(law_class(controller).PARAMETERS)


def _numbers(path: str, value, key: Key, what: str) -> np.ndarray:
    """A scalar or, for a vector key, a scalar (broadcast) or one value per element."""
    values = np.atleast_1d(np.asarray(value, dtype=object))
    size = key.length or 1
    if values.ndim != 1 or values.size not in (1, size) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in values):
        count = f'a number or {size} numbers' if key.length else 'a number'
        raise ConfigurationError(f'dispersions.{path}: {what} must be {count}, got {value!r}')
    return np.broadcast_to(values.astype(float), (size,)).copy()


def _in_range(path: str, key: Key, low: np.ndarray, high: np.ndarray, kind: str) -> None:
    minimum, maximum = key.spec.minimum, key.spec.maximum
    if minimum is not None and np.any(low < minimum) or (
            maximum is not None and np.any(high > maximum)):
        raise ConfigurationError(f'dispersions.{path}: {kind} [{_show(low)}, {_show(high)}] '
                                 f'leaves the validated range [{minimum}, {maximum}]')


def _show(values: np.ndarray) -> str:
    return f'{values[0]:g}' if np.all(values == values[0]) else str([float(v) for v in values])


def parse_dispersion(path: str, entry, controller: str) -> Dispersion:
    key = key_type(path, controller)
    if not isinstance(entry, dict):
        raise ConfigurationError(f'dispersions.{path}: expected a mapping like '
                                 f'{{uniform: [low, high]}}, got {entry!r}')
    entry = dict(entry)
    shared = entry.pop('shared', False)
    if not isinstance(shared, bool) or (shared and key.length is None):
        raise ConfigurationError(f'dispersions.{path}: shared (one draw for every element) '
                                 f'is true or false, for a vector key only')
    if len(entry) != 1 or next(iter(entry)) not in DISTRIBUTIONS:
        raise ConfigurationError(f'dispersions.{path}: give exactly one distribution of '
                                 f'{", ".join(DISTRIBUTIONS)}; got {sorted(entry)}')
    kind, arguments = next(iter(entry.items()))
    if kind == 'choice':
        values = arguments.get('values') if isinstance(arguments, dict) else arguments
        weights = arguments.get('weights') if isinstance(arguments, dict) else None
        if not isinstance(values, list) or not values:
            raise ConfigurationError(f'dispersions.{path}: choice needs a non-empty list of '
                                     f'values')
        checked = [key.check(value) for value in values]
        if weights is not None:
            if (not isinstance(weights, list) or len(weights) != len(values) or not all(
                    isinstance(w, (int, float)) and w >= 0 for w in weights) or sum(weights) <= 0):
                raise ConfigurationError(f'dispersions.{path}: choice weights must be '
                                         f'{len(values)} non-negative numbers, not all zero')
            weights = [float(w) / sum(weights) for w in weights]
        return Dispersion(path, kind, {'values': checked, 'weights': weights}, key, shared)
    if not key.spec.numeric:
        raise ConfigurationError(f'dispersions.{path}: {kind} does not fit a {key.spec.type} '
                                 f'parameter; use choice')
    if kind in ('uniform', 'log_uniform'):
        if not isinstance(arguments, list) or len(arguments) != 2:
            raise ConfigurationError(f'dispersions.{path}: {kind} takes [low, high]')
        low, high = (_numbers(path, value, key, bound)
                     for value, bound in zip(arguments, ('low', 'high')))
        if np.any(low > high) or (kind == 'log_uniform' and np.any(low <= 0)):
            raise ConfigurationError(f'dispersions.{path}: {kind} needs '
                                     f'{"0 < " if kind == "log_uniform" else ""}low <= high')
        _in_range(path, key, low, high, kind)
        return Dispersion(path, kind, {'low': low, 'high': high}, key, shared)
    names = ('mean', 'std') + (('low', 'high') if kind == 'truncated_normal' else ())
    if not isinstance(arguments, dict) or set(arguments) != set(names):
        raise ConfigurationError(f'dispersions.{path}: {kind} takes {{{", ".join(names)}}}')
    values = {name: _numbers(path, arguments[name], key, name) for name in names}
    if np.any(values['std'] <= 0):
        raise ConfigurationError(f'dispersions.{path}: {kind} needs std > 0')
    if kind == 'truncated_normal':
        if np.any(values['low'] >= values['high']):
            raise ConfigurationError(f'dispersions.{path}: truncated_normal needs low < high')
        _in_range(path, key, values['low'], values['high'], kind)
    return Dispersion(path, kind, values, key, shared)


def apply_values(base: scenarios.Scenario, values: dict, name: str) -> scenarios.Scenario:
    """The base scenario with key path -> value assignments applied, validated."""
    document = {**base.document(), 'name': name, 'source': base.source}
    for path, value in values.items():
        section, _, key = path.partition('.')
        if key:
            document[section] = {**document.get(section, {}), key: value}
        else:
            document[path] = value
    return scenarios.validate(document, name)


def _overrides(data: dict, controller: str) -> dict:
    """Top-level scenario keys of the spec (``plant: {...}`` or ``plant.x: ...``) by path."""
    values = {}
    for name, value in data.items():
        if name in SPEC_KEYS:
            continue
        if name in ('plant', 'controller_gains'):
            if not isinstance(value, dict):
                raise ConfigurationError(f'{name}: must be a mapping of parameters')
            values.update({f'{name}.{key}': item for key, item in value.items()})
        else:
            values[name] = value
    checked = {}
    for path, value in values.items():
        if path in ('name', 'description'):
            raise ConfigurationError(f'{path}: a campaign names its runs itself')
        checked[path] = key_type(path, controller).check(value)
        if isinstance(checked[path], np.ndarray):
            checked[path] = [float(v) for v in checked[path]]
    return checked


def parse_spec(data, source: str = '<spec>', runs: int | None = None) -> CampaignSpec:
    """Validate a spec document; ``runs`` (the --runs option) wins over its own."""
    if not isinstance(data, dict):
        raise ConfigurationError(f'{source}: a campaign spec must be a YAML mapping')
    if 'base' not in data:
        raise ConfigurationError('base: missing (a shipped scenario name or a scenario file)')
    base_name = data['base']
    if isinstance(base_name, str) and not os.path.isabs(base_name) and base_name.endswith(
            ('.yaml', '.yml')) and not os.path.isfile(base_name):
        # A scenario file next to the spec.
        base_name = os.path.join(os.path.dirname(os.path.abspath(source)), base_name)
    try:
        base = scenarios.load_scenario(str(base_name))
    except ConfigurationError as error:
        raise ConfigurationError(f'base: {error}') from None
    controller = data.get('controller', base.controller)
    overrides = _overrides(data, controller if isinstance(controller, str) else base.controller)
    base = apply_values(base, overrides, base.name)
    if base.live or 'live' in (data.get('dispersions') or {}):
        raise ConfigurationError('live: a campaign is watched through its progress, not its '
                                 'runs (every run would serve on one port); watch one run '
                                 'with scripts/sil.sh --live')
    runs = data.get('runs', 1) if runs is None else runs
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_RUNS:
        raise ConfigurationError(f'runs: must be an integer in [1, {MAX_RUNS}], got {runs!r}')
    seed = data.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigurationError(f'seed: must be a non-negative integer, got {seed!r}')
    sampling = data.get('sampling', 'random')
    if sampling not in SAMPLINGS:
        raise ConfigurationError(f'sampling: must be one of {", ".join(SAMPLINGS)}, '
                                 f'got {sampling!r}')
    keep = data.get('keep_recordings', 'all')
    if keep not in KEEP_RECORDINGS:
        raise ConfigurationError(f'keep_recordings: must be one of {", ".join(KEEP_RECORDINGS)}, '
                                 f'got {keep!r}')
    entries = data.get('dispersions') or {}
    if not isinstance(entries, dict):
        raise ConfigurationError('dispersions: must be a mapping of key path -> distribution')
    dispersions = [parse_dispersion(str(path), entry, base.controller)
                   for path, entry in entries.items()]
    criteria = parse_criteria(data.get('criteria'))
    name = data.get('name') or os.path.splitext(os.path.basename(source))[0]
    if not isinstance(name, str) or not name.replace('-', '').replace('_', '').isalnum():
        raise ConfigurationError(f'name: letters, digits, - and _ only, got {name!r}')
    spec = CampaignSpec(name, base, runs, seed, sampling, dispersions, criteria, keep,
                        str(data.get('description', '')), source, copy.deepcopy(data))
    samples = sample(spec)     # an out-of-range draw is a bad spec, found before any run
    durations = [values['duration_s'] for values in samples if 'duration_s' in values]
    check_criteria_windows(criteria, min(durations) if durations else base.duration_s)
    return spec


def parse_criteria(entries) -> dict[str, dict]:
    """The spec's ``criteria:``, each a registered criterion (``rlv_analysis.criteria``) with
    its settings checked and defaults filled in; none given: the tracking verdict.
    ConfigurationError naming the key."""
    if entries is None:
        return run_criteria.default_criteria()
    if not isinstance(entries, dict) or not entries:
        raise ConfigurationError('criteria: must be a non-empty mapping of criterion -> settings')
    return {name: run_criteria.criterion_of(name).settings(settings)
            for name, settings in entries.items()}


def check_criteria_windows(criteria: dict, duration_s: float) -> None:
    """A criterion that cannot judge the runs is a spec error: its window after ``after_s``
    (the setting of that name, in any criterion) must lie inside the (shortest) run."""
    for name, settings in criteria.items():
        after_s = settings.get('after_s')
        if after_s is not None and after_s >= duration_s:
            raise ConfigurationError(
                f'criteria.{name}: its window (after {after_s:g} s) lies outside the runs, '
                f'which are {duration_s:g} s long: lower after_s or lengthen duration_s')


def load_spec(path: str, runs: int | None = None) -> CampaignSpec:
    try:
        with open(path, encoding='utf-8') as handle:
            data = yaml_documents.load(handle)
    except FileNotFoundError:
        raise ConfigurationError(f'{path}: campaign spec not found') from None
    except yaml.YAMLError as error:
        raise ConfigurationError(f'{path}: not valid YAML ({error})'.replace('\n', ' ')) from None
    except UnicodeDecodeError as error:
        raise ConfigurationError(f'{path}: not UTF-8 text (byte {error.start})') from None
    scenario_keys = set(scenarios.scenario_parameters())
    unknown = sorted(set(data or {}) - set(SPEC_KEYS) - scenario_keys) if isinstance(
        data, dict) else []
    dotted = [key for key in unknown if '.' in str(key)]
    if sorted(set(unknown) - set(dotted)):
        raise ConfigurationError(f'{sorted(set(unknown) - set(dotted))[0]}: unknown spec key; '
                                 f'known: {", ".join(SPEC_KEYS)} and the scenario keys')
    return parse_spec(data, path, runs)
