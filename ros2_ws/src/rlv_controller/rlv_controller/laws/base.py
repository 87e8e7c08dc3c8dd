"""Common interface of the attitude control laws (no ROS).

A law is a class derived from :class:`ControlLaw` with a ``PARAMETERS`` table
of ``rlv_common.params.ParameterSpec`` rows (the bench's one schema; per-axis gains are
lists of three with ``broadcast``); the defaults of that table are the law's shipped
(tuned) gain set. The controller node declares every entry of that table as a
ROS parameter, validates it with :func:`validate_params` and then only calls
:meth:`ControlLaw.reset` and :meth:`ControlLaw.step`; adding a law means
writing the class and adding one line to ``rlv_controller.laws.REGISTRY`` (or
calling ``rlv_controller.laws.register_law``). See docs/design.md section 6,
"Control laws as implemented".

Conventions: attitude = [alpha, beta, sigma] (rad), body rate = [p, q, r]
(rad/s, FRD body axes), torque = [L, M, N] (N m). A step covers one control
period of the length given to the constructor. The torque returned is the
*commanded* torque; the plant applies the real saturation.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from rlv_common.params import ConfigurationError, ParameterSpec, table, validate_value

__all__ = ['ParameterSpec', 'table', 'ControlLaw', 'ControlOutput', 'validate_params']

# Diagnostics every law must provide (each a 3-vector).
REQUIRED_DIAGNOSTICS = ('s1', 's2', 'rate_command', 'adaptive_estimates', 'saturation_degree')


@dataclass
class ControlOutput:
    """Result of one control step.

    ``torque_Nm``: commanded body torque [L, M, N] (N m), before saturation.
    ``diagnostics``: name -> 3-vector; at least ``REQUIRED_DIAGNOSTICS``.
    """

    torque_Nm: np.ndarray
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)


def validate_params(law_class: type['ControlLaw'], params: dict | None) -> dict[str, Any]:
    """Return the complete, validated gain set of ``law_class`` (vectors as numpy arrays).

    Missing names take their default. Raises ConfigurationError (a ValueError) naming
    the parameter for an unknown name, a wrong type, a non-finite or out-of-range value,
    or a law-specific inconsistency (``check_params``).
    """
    params = dict(params or {})
    unknown = sorted(set(params) - set(law_class.PARAMETERS))
    if unknown:
        raise ConfigurationError(f'unknown parameter(s) {unknown} for law {law_class.NAME!r}; '
                                 f'known: {sorted(law_class.PARAMETERS)}')
    result: dict[str, Any] = {}
    for name, spec in law_class.PARAMETERS.items():
        try:
            value = validate_value(spec, params.get(name, spec.default))
        except ConfigurationError as error:
            raise ConfigurationError(f'{error} ({spec.description})') from None
        result[name] = np.array(value) if isinstance(value, list) else value
    law_class.check_params(result)
    return result


def check_odd_ratio(params: dict, numerator: str, denominator: str) -> None:
    """Fast terminal exponents q/p: positive odd integers with q < p, or q = p = 1 (the
    power term linear: the ``terminal`` ablation)."""
    q, p = params[numerator], params[denominator]
    if q % 2 == 0 or p % 2 == 0 or not (q < p or q == p == 1):
        raise ValueError(f'parameters {numerator!r} = {q} and {denominator!r} = {p} must be '
                         f'positive odd integers with {numerator} < {denominator} '
                         f'(or both 1: linear)')


def kinematics_matrix_inverse(alpha_rad: float, beta_rad: float) -> np.ndarray:
    """Closed-form R^-1: [p, q, r] = R^-1 [alpha', beta', sigma'] (valid for |beta| < 90 deg).

    R(alpha, beta) = [[-cos(a) tan(b), 1, -sin(a) tan(b)],
                      [ sin(a),        0, -cos(a)       ],
                      [ cos(a) sec(b), 0,  sin(a) sec(b)]]
    with [alpha, beta, sigma]' = R [p, q, r]; det R = -sec(beta). The controller's
    own copy, so that it does not depend on the plant package.
    """
    sa, ca = math.sin(alpha_rad), math.cos(alpha_rad)
    sb, cb = math.sin(beta_rad), math.cos(beta_rad)
    return np.array([[0.0, sa, ca * cb],
                     [1.0, 0.0, sb],
                     [0.0, -ca, sa * cb]])


PRESETS = ('bench', 'paper')     # a law's gain sets: as shipped, or every addition off
DEFAULT_PRESET = 'bench'


@dataclass(frozen=True)
class Addition:
    """One of the bench's additions to a law of the paper: the parameter that switches it,
    the value that gives the paper's law (the ``paper`` preset) and what it does."""
    parameter: str
    paper_value: Any
    what: str


@dataclass(frozen=True)
class Ablation:
    """One element of a law taken out (docs/baselines.md): its name (``--ablate NAME``), the
    gains that take it out (over the preset, under the scenario's controller_gains) and
    what it removes."""
    name: str
    gains: dict
    what: str


def ablation_list(names) -> tuple[str, ...]:
    """'terminal,adaptive' (or a sequence of names) as a tuple of names; '' is none."""
    if isinstance(names, str):
        names = names.split(',')
    return tuple(name.strip() for name in names if name.strip())


class ControlLaw(abc.ABC):
    """Attitude control law: (attitude, body rate, command) -> commanded torque.

    Subclasses set ``NAME``, ``PARAMETERS`` and implement ``reset`` and ``step``.
    The constructor validates ``params`` (missing names take defaults) and stores
    the validated set in ``self.params``.
    """

    NAME: ClassVar[str] = 'abstract'
    PARAMETERS: ClassVar[dict[str, ParameterSpec]] = {}
    # The bench's additions to the paper's law (docs/design.md, "Presets"): the ``paper``
    # preset sets each to its paper value; ``bench`` keeps the PARAMETERS defaults.
    ADDITIONS: ClassVar[tuple[Addition, ...]] = ()
    # False for a law that is not the paper's (the industry baselines, docs/baselines.md).
    OF_THE_PAPER: ClassVar[bool] = True
    # The law's own elements that can be taken out, one at a time or together.
    ABLATIONS: ClassVar[tuple[Ablation, ...]] = ()

    @classmethod
    def ablation_gains(cls, names) -> dict[str, Any]:
        """The gains that take out the ablations ``names`` ('a,b' or a sequence; ValueError
        in one line for a name the law does not have)."""
        known = {ablation.name: ablation for ablation in cls.ABLATIONS}
        gains: dict[str, Any] = {}
        for name in ablation_list(names):
            if name not in known:
                available = ', '.join(known) if known else 'none'
                raise ValueError(f'unknown ablation {name!r} of law {cls.NAME!r}; '
                                 f'available: {available}')
            gains.update(known[name].gains)
        return gains

    @classmethod
    def preset_gains(cls, preset: str) -> dict[str, Any]:
        """The gains ``preset`` sets over the defaults (ValueError for an unknown name)."""
        if preset not in PRESETS:
            raise ValueError(f'unknown preset {preset!r}; available: {", ".join(PRESETS)}')
        if preset == 'bench':
            return {}
        return {addition.parameter: addition.paper_value for addition in cls.ADDITIONS}

    def __init__(self, params: dict | None, nominal_inertia_kgm2: np.ndarray,
                 control_period_s: float):
        inertia = np.asarray(nominal_inertia_kgm2, dtype=float)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ValueError(f'nominal inertia must be a finite 3x3 matrix, got shape '
                             f'{inertia.shape}')
        if not np.allclose(inertia, inertia.T) or np.min(np.linalg.eigvalsh(inertia)) <= 0.0:
            raise ValueError('nominal inertia must be symmetric positive definite')
        if not (math.isfinite(control_period_s) and 0.0 < control_period_s <= 1.0):
            raise ValueError(f'control period must be in (0, 1] s, got {control_period_s}')
        self.params = validate_params(type(self), params)
        self.J0 = inertia
        self.dt = float(control_period_s)
        self.reset()

    @classmethod
    def check_params(cls, params: dict[str, Any]) -> None:
        """Law-specific consistency checks beyond ranges (raise ValueError)."""

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget all internal state; the next step re-initialises from its inputs."""

    @abc.abstractmethod
    def step(self, attitude_rad: np.ndarray, body_rate_radps: np.ndarray,
             command_rad: np.ndarray) -> ControlOutput:
        """One control period: inputs sampled now, torque held until the next step."""
