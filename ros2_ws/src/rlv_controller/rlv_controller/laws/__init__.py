"""Attitude control laws (no ROS): the one registry and the factory.

``REGISTRY`` maps a law's name to its class or to an import path
``'package.module:Class'``; a path is imported only when the law is used, so
a law can live in any importable module. Adding a law is one module plus one
line here (or one ``register_law`` call from a plugin or a test). Everything
else (the controller node's ``controller`` choices and gain parameters, the
scenarios, ``--controller``) asks this module:

    law_names()                    registered names, in registration order
    LAWS                           live read-only mapping name -> law class
    law_class(name)                the class (imported on first use)
    make_law(name, params, J0, dt[, kernel]) an instance with validated gains
    law_class(name).preset_gains(preset)  the gains of a preset (PRESETS: bench, paper)
    law_class(name).ablation_gains('a,b') the gains that take out the law's ABLATIONS
    ablation_variants()            (law, ablation) of every registered law's ablations
    register_law(name, target)     add a law at run time
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

import numpy as np

from rlv_controller.laws.base import (
    DEFAULT_PRESET,
    PRESETS,
    Ablation,
    Addition,
    ControlLaw,
    ControlOutput,
    ParameterSpec,
    validate_params,
)

# name -> law class or 'package.module:Class'. One line per law.
REGISTRY: dict[str, type[ControlLaw] | str] = {
    'cabftsmc': 'rlv_controller.laws.cabftsmc:CABFTSMC',
    'abftsmc': 'rlv_controller.laws.abftsmc:ABFTSMC',
    'bosmc': 'rlv_controller.laws.bosmc:BOSMC',
    'ndi_pi': 'rlv_controller.laws.ndi:NDIPI',       # industry baselines (docs/baselines.md)
    'indi': 'rlv_controller.laws.ndi:INDI',
}

DEFAULT_LAW = 'cabftsmc'

__all__ = ['REGISTRY', 'DEFAULT_LAW', 'PRESETS', 'DEFAULT_PRESET', 'Addition', 'Ablation',
           'LAWS', 'law_names', 'law_class', 'make_law', 'register_law', 'additions_table',
           'ablation_variants',
           'ControlLaw', 'ControlOutput', 'ParameterSpec', 'validate_params']


def law_names() -> tuple[str, ...]:
    """The names registered now (read at call time, so run-time registrations count)."""
    return tuple(REGISTRY)


def _unknown(name: str) -> ValueError:
    return ValueError(f'unknown control law {name!r}; available: {", ".join(sorted(REGISTRY))}')


def _import_target(name: str, target: str) -> type:
    module_name, _, attribute = target.partition(':')
    try:
        return getattr(importlib.import_module(module_name), attribute)
    except (ImportError, AttributeError) as error:
        raise ValueError(f'control law {name!r}: cannot import {target!r} ({error})') from None


def law_class(name: str) -> type[ControlLaw]:
    """The class registered as ``name``; ValueError for an unknown name or a bad target."""
    try:
        target = REGISTRY[name]
    except (KeyError, TypeError):
        raise _unknown(name) from None
    resolved = _import_target(name, target) if isinstance(target, str) else target
    if not (isinstance(resolved, type) and issubclass(resolved, ControlLaw)):
        raise ValueError(f'control law {name!r}: {target!r} is not a ControlLaw subclass')
    return resolved


def register_law(name: str, target: type[ControlLaw] | str, replace: bool = False) -> None:
    """Register ``target`` (a ControlLaw subclass or 'package.module:Class') as ``name``.

    A string target is checked for its form only; it is imported on first use.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f'control law name must be an identifier, got {name!r}')
    if name in REGISTRY and not replace:
        raise ValueError(f'control law {name!r} is already registered ({REGISTRY[name]!r})')
    if isinstance(target, str):
        module_name, colon, attribute = target.partition(':')
        if not (colon and module_name and attribute.isidentifier()):
            raise ValueError(f"control law target must be 'package.module:Class', got {target!r}")
    elif not (isinstance(target, type) and issubclass(target, ControlLaw)):
        raise ValueError(f'control law {name!r}: {target!r} is not a ControlLaw subclass')
    REGISTRY[name] = target


class _LawView(Mapping):
    """``LAWS``: name -> class over the current ``REGISTRY`` (classes resolved lazily)."""

    def __getitem__(self, name: str) -> type[ControlLaw]:
        if name not in REGISTRY:
            raise KeyError(name)
        return law_class(name)

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(REGISTRY))

    def __len__(self) -> int:
        return len(REGISTRY)

    def __repr__(self) -> str:
        return f'LAWS({", ".join(REGISTRY)})'


LAWS: Mapping[str, type[ControlLaw]] = _LawView()


def make_law(name: str, params: dict | None, nominal_inertia_kgm2: np.ndarray,
             control_period_s: float, kernel: str = 'python') -> ControlLaw:
    """Instantiate the law registered as ``name`` (ValueError for an unknown name).

    ``kernel`` 'compiled': the numba-compiled step for a law that has one (a
    ``kernel_law.KernelLaw``, bit-identical to its pure step); other laws run as written."""
    from rlv_controller.laws.kernel_law import KernelLaw
    cls = law_class(name)
    if issubclass(cls, KernelLaw):
        return cls(params, nominal_inertia_kgm2, control_period_s, kernel=kernel)
    return cls(params, nominal_inertia_kgm2, control_period_s)


def ablation_variants() -> list[tuple[str, str]]:
    """(law name, ablation name) for every ablation of every registered law."""
    return [(name, ablation.name) for name in law_names()
            for ablation in law_class(name).ABLATIONS]


def additions_table() -> list[str]:
    """docs/design.md's table of every law's additions, on or off in each preset (a test
    keeps the document equal to it)."""
    def shown(value) -> str:
        return ('on' if value else 'off') if isinstance(value, bool) else f'{value:g}'
    lines = ['| law | addition (parameter) | what it does | `bench` | `paper` |',
             '|---|---|---|---|---|']
    for name in law_names():
        law = law_class(name)
        for addition in law.ADDITIONS:
            bench = law.PARAMETERS[addition.parameter].default
            what = addition.what.replace('|', '\\|')
            lines.append(f'| {name} | `{addition.parameter}` | {what} | '
                         f'{shown(bench)} | {shown(addition.paper_value)} |')
        if not law.ADDITIONS:
            what = ("the paper's law in both presets" if law.OF_THE_PAPER else
                    'not a law of the paper (an industry baseline): the presets change nothing')
            lines.append(f'| {name} | none | {what} | — | — |')
    return lines
