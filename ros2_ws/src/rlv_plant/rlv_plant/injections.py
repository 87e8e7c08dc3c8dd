"""What the plant injects into the equations of motion: disturbance torque, inertia error.

The plant alone owns them, as it owns the non-idealities between the controller and the
vehicle (``rlv_plant.non_ideal``: sensors, actuator, saturation, message drops), so every
controller is tested against the same, recorded, truth (pure numpy).
"""

from __future__ import annotations

import math

import numpy as np

from rlv_common import small_matrix


class Disturbance:
    """External disturbance torque d(t) in N m (base class: none)."""

    def torque_Nm(self, time_s: float) -> np.ndarray:
        return np.zeros(3)

    def breakpoints_s(self, start_s: float, end_s: float) -> list[float]:
        """Times strictly inside (start, end) where d(t) has a kink (the plant cuts there)."""
        return []


class NoDisturbance(Disturbance):
    pass


class ReferenceSinusoidDisturbance(Disturbance):
    """d(t) = A (1 + sin(pi t / T1 + phi) + sin(pi t / T2 + phi)) [1, 1, 1] N m.

    docs/design.md, section 5 "Reference scenario"; the phase phi (0 there)
    lets a campaign meet the disturbance at another point of its cycle.
    """

    def __init__(self, amplitude_Nm: float = 1.0e4, period1_s: float = 125.0,
                 period2_s: float = 250.0, phase_rad: float = 0.0):
        self.amplitude_Nm = float(amplitude_Nm)
        self.period1_s = float(period1_s)
        self.period2_s = float(period2_s)
        self.phase_rad = float(phase_rad)

    def torque_Nm(self, time_s: float) -> np.ndarray:
        phase = self.phase_rad
        value = self.amplitude_Nm * (1.0 + math.sin(math.pi * time_s / self.period1_s + phase)
                                     + math.sin(math.pi * time_s / self.period2_s + phase))
        return np.array((value, value, value))


class ConstantDisturbance(Disturbance):
    def __init__(self, torque_Nm):
        self.value_Nm = np.asarray(torque_Nm, dtype=float).reshape(3)

    def torque_Nm(self, time_s: float) -> np.ndarray:
        return self.value_Nm.copy()


class StepDisturbance(Disturbance):
    """Zero before ``step_time_s``, ``torque_Nm`` from then on."""

    def __init__(self, torque_Nm, step_time_s: float):
        self.value_Nm = np.asarray(torque_Nm, dtype=float).reshape(3)
        self.step_time_s = float(step_time_s)

    def torque_Nm(self, time_s: float) -> np.ndarray:
        return self.value_Nm.copy() if time_s >= self.step_time_s else np.zeros(3)

    def breakpoints_s(self, start_s: float, end_s: float) -> list[float]:
        return [self.step_time_s] if start_s < self.step_time_s < end_s else []


class BandLimitedRandomDisturbance(Disturbance):
    """Gaussian noise through a first-order low-pass, independent per axis, seeded.

    Samples are drawn on a fixed 1 ms grid (``sample_period_s``) and
    interpolated linearly, so the torque at a time does not depend on the
    integration step or on the order of queries: a seed gives one history.
    ``std_Nm`` is the stationary standard deviation, ``bandwidth_hz`` the
    filter's corner frequency.
    """

    BLOCK = 4096

    def __init__(self, std_Nm: float, bandwidth_hz: float, seed: int = 0,
                 sample_period_s: float = 1e-3):
        if not (std_Nm >= 0.0 and bandwidth_hz > 0.0 and sample_period_s > 0.0):
            raise ValueError('random disturbance needs std >= 0, bandwidth > 0, sample period > 0')
        self.sample_period_s = float(sample_period_s)
        self.decay = math.exp(-2.0 * math.pi * bandwidth_hz * sample_period_s)
        self.gain = std_Nm * math.sqrt(1.0 - self.decay ** 2)
        self.std_Nm = float(std_Nm)
        self.rng = np.random.default_rng(seed)
        self.samples = np.zeros((1, 3))
        self.samples[0] = std_Nm * self.rng.standard_normal(3)   # start in steady state

    def _extend_to(self, index: int) -> None:
        while self.samples.shape[0] <= index:
            noise = self.rng.standard_normal((self.BLOCK, 3))
            block = np.empty((self.BLOCK, 3))
            previous = self.samples[-1]
            for row in range(self.BLOCK):
                previous = self.decay * previous + self.gain * noise[row]
                block[row] = previous
            self.samples = np.vstack((self.samples, block))

    def breakpoints_s(self, start_s: float, end_s: float) -> list[float]:
        """The sample grid inside (start, end); points within 1 ns of an end are not cuts."""
        period = self.sample_period_s
        first = math.floor(start_s / period) + 1
        return [index * period for index in range(first, math.ceil(end_s / period) + 1)
                if start_s + 1e-9 < index * period < end_s - 1e-9]

    def torque_Nm(self, time_s: float) -> np.ndarray:
        if time_s < 0.0:
            raise ValueError('disturbance time must be >= 0')
        position = time_s / self.sample_period_s
        index = int(position)
        self._extend_to(index + 1)
        fraction = position - index
        return (1.0 - fraction) * self.samples[index] + fraction * self.samples[index + 1]


DISTURBANCE_MODELS = ('none', 'reference_sinusoid', 'constant', 'step', 'band_limited_random')


def make_disturbance(model: str, amplitude_Nm: float = 1.0e4, constant_Nm=(0.0, 0.0, 0.0),
                     step_time_s: float = 0.0, random_std_Nm: float = 1.0e4,
                     random_bandwidth_hz: float = 1.0, random_seed: int = 0,
                     phase_rad: float = 0.0) -> Disturbance:
    """Build a disturbance model by name (one of ``DISTURBANCE_MODELS``)."""
    if model == 'none':
        return NoDisturbance()
    if model == 'reference_sinusoid':
        return ReferenceSinusoidDisturbance(amplitude_Nm, phase_rad=phase_rad)
    if model == 'constant':
        return ConstantDisturbance(constant_Nm)
    if model == 'step':
        return StepDisturbance(constant_Nm, step_time_s)
    if model == 'band_limited_random':
        return BandLimitedRandomDisturbance(random_std_Nm, random_bandwidth_hz, random_seed)
    raise ValueError(f'unknown disturbance model {model!r}; expected one of {DISTURBANCE_MODELS}')


def true_inertia(nominal_kgm2: np.ndarray, error_scale: float = 0.0,
                 error_matrix_kgm2: np.ndarray | None = None,
                 perturbation=None) -> np.ndarray:
    """Plant inertia J = J0 (1 + scale) + dJ, then the congruence ``perturbation``.

    ``perturbation``: the six elements [p11, p22, p33, p12, p13, p23] of a
    symmetric matrix P (dimensionless); J becomes E J E with E = expm(P / 2),
    symmetric positive definite, so J stays symmetric positive definite for any
    P (a full perturbation of moments and products of inertia; first order:
    dJ = (P J + J P) / 2). All zeros leave J untouched.
    """
    nominal = np.asarray(nominal_kgm2, dtype=float)
    inertia = nominal * (1.0 + float(error_scale))
    if error_matrix_kgm2 is not None:
        inertia = inertia + np.asarray(error_matrix_kgm2, dtype=float)
    if perturbation is not None and np.any(np.asarray(perturbation, dtype=float) != 0.0):
        # Scalar arithmetic in a fixed order (rlv_common.small_matrix), not eigh and BLAS
        # products: the same inertia, to the bit, on every machine.
        congruence = small_matrix.exponential(
            small_matrix.as_rows(0.5 * symmetric_from_elements(perturbation)))
        inertia = np.array(small_matrix.product(
            small_matrix.product(congruence, small_matrix.as_rows(inertia)), congruence))
        inertia = 0.5 * (inertia + inertia.T)     # exact symmetry after rounding
    return inertia


def symmetric_from_elements(elements) -> np.ndarray:
    """[a11, a22, a33, a12, a13, a23] -> the symmetric 3x3 matrix."""
    a11, a22, a33, a12, a13, a23 = (float(value) for value in elements)
    return np.array([[a11, a12, a13], [a12, a22, a23], [a13, a23, a33]])
