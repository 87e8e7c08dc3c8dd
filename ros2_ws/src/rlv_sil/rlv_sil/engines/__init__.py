"""The one door to fly a run: ``run(settings, run_dir, engine=...)``.

Engines (one set of names, used by sil.sh, campaigns, the reproduction and the pytest
plugin): ``graph`` - the node processes ``ros2 run`` would start (``--composed`` /
``--one-process``: some or all of them in one process); ``in_process`` - the four nodes in
the caller's process under an in-process executor; ``direct`` - no graph, the same plant,
law and digest in one loop (model-in-the-loop, docs/design.md §11). ``settings_for``
resolves a scenario once into the ``RunSettings`` every engine only reads.
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib
import os
import sys

import yaml
from rlv_recording.run_layout import bag_directory

from rlv_common.exit_codes import EXIT_USAGE
from rlv_common.owned_paths import PathRefused, check_owned_directory
from rlv_common.params import ConfigurationError
from rlv_common.run_settings import RunSettings
from rlv_sil import scenario as scenarios
from rlv_sil.engines.options import RunOptions
from rlv_sil.outcome import RunOutcome

GRAPH, IN_PROCESS, DIRECT = 'graph', 'in_process', 'direct'
ENGINES = (GRAPH, IN_PROCESS, DIRECT)
# Imported when chosen: the graph engines load rclpy, the direct engine does not.
ENGINE_MODULES = {GRAPH: 'rlv_sil.engines.processes', IN_PROCESS: 'rlv_sil.engines.in_process',
                  DIRECT: 'rlv_sil.engines.direct'}
FORMER_NAMES = {'processes': GRAPH}     # the pytest plugin's name for the graph engine


def engine_name(name: str) -> str:
    """``name`` if it is an engine; ConfigurationError naming the engines otherwise."""
    if name in ENGINES:
        return name
    hint = f" ('{name}' is now '{FORMER_NAMES[name]}')" if name in FORMER_NAMES else ''
    raise ConfigurationError(f'engine: one of {", ".join(ENGINES)}, got {name!r}{hint}')


def recorder_overrides(assignments) -> dict:
    """``--recorder-param NAME:=VALUE`` options as parameter values (YAML scalars, as ROS
    reads ``-p``); resolve_run validates them with the rest of the run."""
    values = {}
    for assignment in assignments:
        name, separator, text = assignment.partition(':=')
        if not separator or not name:
            raise ConfigurationError(f'--recorder-param needs NAME:=VALUE, got {assignment!r}')
        try:
            values[name] = yaml.safe_load(text) if text else ''
        except yaml.YAMLError:
            values[name] = text
    return values


def settings_for(scenario: scenarios.Scenario, run_dir: str, recorder_params=()
                 ) -> RunSettings:
    """``scenario`` resolved and validated once for a run into ``run_dir``, before anything
    is made: a bad value leaves nothing behind (ConfigurationError naming the key)."""
    if os.path.exists(bag_directory(run_dir)) or os.path.exists(
            os.path.join(run_dir, 'summary.json')):
        raise ConfigurationError(f'{run_dir} already holds a run; choose another output')
    try:
        check_owned_directory(run_dir)
    except PathRefused as error:
        raise ConfigurationError(str(error)) from None
    return scenarios.resolve_run(scenario, run_dir, scenarios.GRAPH_ROLES,
                                 recorder_overrides(recorder_params))


def run(settings: RunSettings, run_dir: str, *, engine: str = GRAPH,
        options: RunOptions | None = None, **option_values) -> RunOutcome:
    """Fly ``settings`` (from ``settings_for``) into ``run_dir`` on ``engine``; the options
    are ``RunOptions``' fields (given as an object or as keywords). ConfigurationError for
    what the engine refuses (nothing flown then)."""
    module = importlib.import_module(ENGINE_MODULES[engine_name(engine)])
    options = dataclasses.replace(options or RunOptions(), **option_values)
    return module.run(settings, run_dir, options)


def fly_scenario(scenario: scenarios.Scenario, run_dir: str, *, engine: str = GRAPH,
                 recorder_params=(), **option_values) -> RunOutcome:
    """``settings_for`` then ``run``: a scenario through the door in one call."""
    return run(settings_for(scenario, run_dir, recorder_params), run_dir, engine=engine,
               **option_values)


def default_run_dir(name: str) -> str:
    """``runs/<name>-<UTC timestamp>``: where a run goes without ``--out``."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    return os.path.join('runs', f'{name}-{stamp}')


def or_usage_error(prog: str, call):
    """``call()``; a ConfigurationError exits with ``prog: error: ...`` and EXIT_USAGE."""
    try:
        return call()
    except ConfigurationError as error:
        print(f'{prog}: error: {error}', file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
