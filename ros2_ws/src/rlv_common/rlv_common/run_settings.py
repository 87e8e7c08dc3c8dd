"""One resolved run: what every node of a run is started with (no rclpy).

``rlv_sil.scenario.resolve_run`` builds a ``RunSettings`` once, from the
parameter tables' defaults, the scenario and the command-line overrides, and
validates it there. The runner writes every node's parameter file from it and
``RUN_DIR/settings.json`` (``write``) before any node starts; the summary and
the analysis read it back (``read``) and never re-derive a value from
``params/``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import typing
from dataclasses import dataclass, field

from rlv_common.files import write_atomic
from rlv_common.one_line import shown
from rlv_common.protocol import INTERFACE_VERSION
from rlv_common.torque_limit import TorqueLimits

SETTINGS_FILE = 'settings.json'
FORMAT_VERSION = 1


class SettingsError(RuntimeError):
    """A run directory whose settings.json is missing or unreadable."""


@dataclass
class RunSettings:
    scenario: str
    description: str
    controller: str
    mode: str
    control_rate_hz: float
    duration_s: float
    realtime_factor: float
    guidance: str
    torque_limits: TorqueLimits                  # what the plant applies
    law_torque_limit_Nm: float                   # the bound a saturation-aware law designs for
    law_torque_limit_differs_from_plant: bool    # set so on purpose (law_torque_limit_Nm)
    nodes: dict[str, dict] = field(default_factory=dict)   # node name -> its parameters
    controller_command: str = ''    # an external controller under test (docs/interface.md)
    preset: str = 'bench'           # the law's gain set ('' for an external controller)
    ablate: str = ''                # the law's elements taken out, 'a,b' (docs/baselines.md)

    @property
    def external_controller(self) -> bool:
        return bool(self.controller_command)

    @property
    def period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def label(self) -> str:
        """How figures and tables name the run."""
        preset = ', paper preset' if self.preset == 'paper' else ''
        ablated = f', without {self.ablate}' if self.ablate else ''
        return f'{self.controller.upper()} ({self.scenario}{preset}{ablated})'

    def summary_fields(self) -> dict:
        """What summary.json says of the run's settings (one writer: the runner's)."""
        controller = ({'external': True, 'command': self.controller_command}
                      if self.external_controller else self.controller)
        return {'scenario': self.scenario, 'controller': controller,
                'interface_version': INTERFACE_VERSION, 'mode': self.mode,
                'control_rate_hz': self.control_rate_hz, 'duration_s': self.duration_s,
                'torque_limit': self.torque_limits.text,
                'law_torque_limit_Nm': self.law_torque_limit_Nm,
                'law_torque_limit_differs_from_plant': self.law_torque_limit_differs_from_plant,
                'preset': self.preset, **({'ablate': self.ablate} if self.ablate else {})}

    def to_document(self) -> dict:
        return {'format_version': FORMAT_VERSION, 'scenario': self.scenario,
                'description': self.description, 'controller': self.controller,
                'mode': self.mode, 'control_rate_hz': self.control_rate_hz,
                'duration_s': self.duration_s, 'realtime_factor': self.realtime_factor,
                'guidance': self.guidance, 'torque_limits': self.torque_limits.to_document(),
                'law_torque_limit_Nm': self.law_torque_limit_Nm,
                'law_torque_limit_differs_from_plant': self.law_torque_limit_differs_from_plant,
                'controller_command': self.controller_command, 'preset': self.preset,
                **({'ablate': self.ablate} if self.ablate else {}), 'nodes': self.nodes}

    @classmethod
    def from_document(cls, document: dict) -> 'RunSettings':
        """The settings of a settings.json document; ValueError / KeyError / TypeError where
        it is not one (a value of another type fails here, not deep in a report)."""
        values = {key: value for key, value in document.items() if key != 'format_version'}
        unknown = set(values) - {item.name for item in dataclasses.fields(cls)}
        if unknown:
            raise ValueError('unknown keys ' + ', '.join(shown(str(key)) for key in
                                                         sorted(unknown, key=str)))
        values['torque_limits'] = TorqueLimits.from_document(values['torque_limits'])
        _check_types(values)
        return cls(**values)

    def write(self, run_dir: str) -> str:
        path = os.path.join(run_dir, SETTINGS_FILE)
        write_atomic(path, json.dumps(self.to_document(), indent=2) + '\n')
        return path


def _check_types(values: dict) -> None:
    """Each value of the document of its field's type: floats finite (ints are floats,
    booleans are not), the control rate positive (the period divides by it), nodes a map of
    parameter maps."""
    hints = typing.get_type_hints(RunSettings)
    for item in dataclasses.fields(RunSettings):
        if item.name not in values or item.name == 'torque_limits':
            continue
        value, kind = values[item.name], typing.get_origin(hints[item.name]) or hints[item.name]
        if kind is float:
            fits = (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value))
        else:
            fits = isinstance(value, kind)
        if not fits:
            raise ValueError(f'{item.name} must be {kind.__name__}, got {value!r:.40}')
    if 'control_rate_hz' in values and not values['control_rate_hz'] > 0:
        raise ValueError(f'control_rate_hz must be positive, got {values["control_rate_hz"]!r}')
    for node, parameters in values.get('nodes', {}).items():
        if not isinstance(parameters, dict):
            raise ValueError(f'nodes.{node} must be a map of parameters, got '
                             f'{parameters!r:.40}')


def read(run_dir: str) -> RunSettings:
    """The settings a run was started with; SettingsError naming the file otherwise."""
    path = os.path.join(run_dir, SETTINGS_FILE)
    try:
        with open(path, encoding='utf-8') as handle:
            return RunSettings.from_document(json.load(handle))
    except FileNotFoundError:
        raise SettingsError(f'{path} not found: not a run directory of this bench (its '
                            f'runner writes the resolved settings before the nodes start)'
                            ) from None
    except (OSError, ValueError, KeyError, TypeError, RecursionError) as error:
        raise SettingsError(f'{path}: cannot read the run settings ({shown(str(error))})'
                            ) from None
