"""What a torque-limit setting means: the one type and the one place (no rclpy, no numpy).

The plant's parameters ``torque_limit_mode`` / ``torque_limit_Nm`` /
``torque_limit_lower_Nm`` say which limit the actuator applies; ``of_plant`` turns them
into the one ``TorqueLimits`` (``resolve``: ``symmetric``, lower = -upper; ``none``, no
bound). Every reader takes that object: the plant's saturation stage builds its arrays from
it once (``rlv_plant.non_ideal.actuator``), the run settings carry it (``rlv_sil.scenario``),
the analysis draws and judges against it. ``law_design_bound`` is the one rule for the bound
a saturation-aware law designs for (docs/design.md §5, "Reference scenario").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

NONE, SYMMETRIC, ASYMMETRIC = 'none', 'symmetric', 'asymmetric'
MODES = (NONE, SYMMETRIC, ASYMMETRIC)
# The law's design bound when the plant applies no limit: the top of the law's
# parameter range, i.e. the law never sees its command as saturated.
UNLIMITED_LAW_BOUND_NM = 1.0e9


@dataclass(frozen=True)
class TorqueLimits:
    """Per-axis bounds (roll, pitch, yaw) in N m; ``None`` when the plant applies none.

    Made by ``resolve`` (which checks lower < 0 < upper on every axis)."""

    mode: str
    upper_Nm: tuple[float, float, float] | None
    lower_Nm: tuple[float, float, float] | None

    @property
    def limited(self) -> bool:
        return self.upper_Nm is not None

    @property
    def text(self) -> str:
        """As summary.json and the reports print it ('none' or the roll axis' upper bound)."""
        return 'none' if not self.limited else f'{self.upper_Nm[0]:g} N m'

    def to_document(self) -> dict:
        return {'mode': self.mode, 'upper_Nm': None if self.upper_Nm is None
                else list(self.upper_Nm),
                'lower_Nm': None if self.lower_Nm is None else list(self.lower_Nm)}

    @classmethod
    def from_document(cls, document: dict) -> 'TorqueLimits':
        return resolve(document['mode'], document.get('upper_Nm'), document.get('lower_Nm'))


def resolve(mode: str, upper_Nm, lower_Nm=None) -> TorqueLimits:
    """The bounds a mode and its values mean; ValueError for an unknown mode or bad bounds."""
    if mode not in MODES:
        raise ValueError(f'torque limit mode must be one of {", ".join(MODES)}, got {mode!r}')
    if mode == NONE:
        return TorqueLimits(NONE, None, None)
    upper = tuple(float(value) for value in upper_Nm)
    lower = (tuple(-value for value in upper) if mode == SYMMETRIC
             else tuple(float(value) for value in lower_Nm))
    if len(upper) != 3 or len(lower) != 3:
        raise ValueError('torque limits need three lower and three upper values')
    if not (all(value < 0.0 for value in lower) and all(value > 0.0 for value in upper)):
        raise ValueError('torque limits need lower < 0 < upper on every axis')
    return TorqueLimits(mode, upper, lower)


def of_plant(values: dict) -> TorqueLimits:
    """The limit the plant's validated parameters ask for: the one reading of those rows."""
    return resolve(values['torque_limit_mode'], values['torque_limit_Nm'],
                   values['torque_limit_lower_Nm'])


class LawBound(NamedTuple):
    bound_Nm: float               # what the law's ``torque_limit_Nm`` is set to
    differs_from_plant: bool      # a requested bound other than the plant's (on purpose)


def law_design_bound(limits: TorqueLimits, requested_Nm: float | None = None) -> LawBound:
    """The bound a saturation-aware law designs for: the plant's, i.e. the largest |u| it
    applies on every axis in both directions (``UNLIMITED_LAW_BOUND_NM`` without a limit),
    unless ``requested_Nm`` (the scenario's ``law_torque_limit_Nm``) names another."""
    plant_bound = (min(min(limits.upper_Nm), min(-value for value in limits.lower_Nm))
                   if limits.limited else UNLIMITED_LAW_BOUND_NM)
    if requested_Nm is None:
        return LawBound(plant_bound, False)
    return LawBound(float(requested_Nm), float(requested_Nm) != plant_bound)
