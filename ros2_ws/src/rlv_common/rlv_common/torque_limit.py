"""What a torque-limit setting means: the one place (no rclpy, no numpy).

The plant's parameters ``torque_limit_mode`` / ``torque_limit_Nm`` /
``torque_limit_lower_Nm`` say which limit the actuator applies; ``resolve``
turns them into per-axis bounds (``symmetric``: lower = -upper; ``none``: no
bound). The plant model builds its saturation from them, the run settings
derive the bound a saturation-aware law designs for, and the analysis draws
and judges against them.
"""

from __future__ import annotations

from dataclasses import dataclass

NONE, SYMMETRIC, ASYMMETRIC = 'none', 'symmetric', 'asymmetric'
MODES = (NONE, SYMMETRIC, ASYMMETRIC)
# The law's design bound when the plant applies no limit: the top of the law's
# parameter range, i.e. the law never sees its command as saturated.
UNLIMITED_LAW_BOUND_NM = 1.0e9


@dataclass(frozen=True)
class TorqueLimits:
    """Per-axis bounds (roll, pitch, yaw) in N m; ``None`` when the plant applies none."""

    mode: str
    upper_Nm: tuple[float, float, float] | None
    lower_Nm: tuple[float, float, float] | None

    @property
    def limited(self) -> bool:
        return self.upper_Nm is not None

    @property
    def design_bound_Nm(self) -> float:
        """The largest |u| the plant applies on every axis in both directions."""
        if not self.limited:
            return UNLIMITED_LAW_BOUND_NM
        return min(min(self.upper_Nm), min(-value for value in self.lower_Nm))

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
    """The limit the plant's validated parameters ask for."""
    return resolve(values['torque_limit_mode'], values['torque_limit_Nm'],
                   values['torque_limit_lower_Nm'])
