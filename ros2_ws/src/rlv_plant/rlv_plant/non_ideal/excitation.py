"""Loop-break excitation: a known torque added to the commanded torque at the plant input
(no ROS).

docs/design.md §5, "Non-idealities", and docs/margins.md. The plant input of step k is
u_k = c_k + d_k, with c_k the controller's torque of the step and d_k the excitation
sampled at t_k and held over the period; u_k then enters the actuator chain (delay, lag,
limits). The excitation of each step goes out on /rlv/excitation_torque with the step's
stamp, in its window only, so the broken-loop response (``rlv_analysis.margins``) needs
nothing but the recording.

Signals (``excitation_signal``):

- ``multisine``: a sum of cosines on harmonics of 1 / ``excitation_period_s`` spread
  log-uniformly over [``excitation_min_hz``, ``excitation_max_hz``] (``excitation_lines``
  asked; lines falling on the same harmonic count once), Schroeder's phases
  phi_k = -pi k (k - 1) / N for a low crest factor, scaled so that its peak over a period
  is the axis's ``excitation_amplitude_Nm``. The window is whole periods, at least 3, so
  the response can be averaged and its coherence judged period by period.
- ``chirp``: a logarithmic sweep A sin(2 pi f0 D (exp(t/D) - 1)), D = duration /
  ln(f1/f0), over the window.

Every excited axis carries the same signal: the margins driver excites one axis per run,
so three runs give the 3x3 response. Values are computed with ``math`` per sample in a
fixed order (numpy's vectorised cos may round otherwise on another machine).
"""

from __future__ import annotations

import math

import numpy as np

from rlv_common.params import ParameterSpec
from rlv_common.reference_vehicle import MAX_DURATION_S
from rlv_plant.non_ideal.stage import COMMANDED_TORQUE, Stage, axes, per_axis_row

NONE, MULTISINE, CHIRP = 'none', 'multisine', 'chirp'
SIGNALS = (NONE, MULTISINE, CHIRP)
MIN_PERIODS = 3                 # whole periods in a multisine window (the coherence)
MAX_PERIOD_S = 5.0              # the longest multisine period (issue 34)
MAX_LINES = 400


def multisine_harmonics(min_hz: float, max_hz: float, period_s: float, lines: int
                        ) -> list[int]:
    """The harmonics of 1/period_s nearest to ``lines`` log-spaced frequencies over
    [min_hz, max_hz], each once, ascending."""
    first, last = min_hz * period_s, max_hz * period_s
    if lines == 1:
        return [max(1, round(first))]
    ratio = (last / first) ** (1.0 / (lines - 1))
    harmonics = {max(1, round(first * ratio ** index)) for index in range(lines)}
    return sorted(harmonics)


def multisine_period(harmonics: list[int], samples: int) -> list[float]:
    """One period of the unit-peak Schroeder multisine on ``harmonics``, ``samples`` long."""
    count = len(harmonics)
    phases = [-math.pi * line * (line - 1) / count for line in range(1, count + 1)]
    values = []
    for n in range(samples):
        total = 0.0
        for harmonic, phase in zip(harmonics, phases):
            total += math.cos(2.0 * math.pi * harmonic * n / samples + phase)
        values.append(total)
    peak = max(abs(value) for value in values)
    return [value / peak for value in values]


def log_chirp(steps: int, period_s: float, min_hz: float, max_hz: float) -> list[float]:
    """Unit-amplitude logarithmic sweep from min_hz to max_hz over ``steps`` samples."""
    duration_s = steps * period_s
    scale_s = duration_s / math.log(max_hz / min_hz)
    return [math.sin(2.0 * math.pi * min_hz * scale_s * (math.exp(n * period_s / scale_s)
                                                        - 1.0)) for n in range(steps)]


class LoopBreakExcitation:
    """u_k = c_k + d_k in the window [start, start + duration); ``last_Nm`` is the
    excitation of the step just applied (None outside the window: nothing is published)."""

    def __init__(self, signal: str, amplitude_Nm, start_s: float, duration_s: float,
                 min_hz: float, max_hz: float, period_s: float, lines: int,
                 control_period_s: float, run_duration_s: float):
        self.amplitude_Nm = axes(amplitude_Nm, 'excitation amplitude', high=1.0e8)
        nyquist_hz = 0.5 / control_period_s
        if not 0.0 < min_hz < max_hz <= nyquist_hz:
            raise ValueError(f'excitation: need 0 < excitation_min_hz < excitation_max_hz '
                             f'<= {nyquist_hz:g} Hz (half the control rate), got '
                             f'{min_hz:g}..{max_hz:g} Hz')
        self.start_step = round(start_s / control_period_s)
        self.steps = round(duration_s / control_period_s)
        if start_s + duration_s > run_duration_s + 1e-9:
            raise ValueError(f'excitation: the window {start_s:g} s + {duration_s:g} s ends '
                             f'after the run ({run_duration_s:g} s)')
        if signal == MULTISINE:
            samples = round(period_s / control_period_s)
            if abs(samples * control_period_s - period_s) > 1e-9 * period_s:
                raise ValueError(f'excitation: excitation_period_s {period_s:g} s is not a '
                                 f'whole number of control periods ({control_period_s:g} s)')
            if min_hz < 1.0 / period_s - 1e-9:
                raise ValueError(f'excitation: excitation_min_hz {min_hz:g} Hz is below the '
                                 f'period\'s resolution 1/{period_s:g} s')
            periods = self.steps / samples
            if periods < MIN_PERIODS or abs(periods - round(periods)) > 1e-9:
                raise ValueError(f'excitation: excitation_duration_s {duration_s:g} s must be '
                                 f'a whole number (>= {MIN_PERIODS}) of excitation periods '
                                 f'({period_s:g} s)')
            self.harmonics = multisine_harmonics(min_hz, max_hz, period_s, lines)
            self.table = multisine_period(self.harmonics, samples)
        else:
            if self.steps < 2:
                raise ValueError('excitation: the chirp needs a window of 2 steps or more')
            self.harmonics = []
            self.table = log_chirp(self.steps, control_period_s, min_hz, max_hz)
        self.last_Nm: np.ndarray | None = None

    def value(self, step: int) -> np.ndarray | None:
        """The excitation of control step ``step`` (None outside the window)."""
        offset = step - self.start_step
        if not 0 <= offset < self.steps:
            return None
        return self.amplitude_Nm * self.table[offset % len(self.table)]

    def apply(self, torque_Nm: np.ndarray, time_s: float, period_s: float) -> np.ndarray:
        self.last_Nm = self.value(round(time_s / period_s))
        return torque_Nm if self.last_Nm is None else torque_Nm + self.last_Nm


def _excitation(values: dict, period_s: float) -> LoopBreakExcitation | None:
    if values['excitation_signal'] == NONE or not np.any(values['excitation_amplitude_Nm']):
        return None
    return LoopBreakExcitation(
        values['excitation_signal'], values['excitation_amplitude_Nm'],
        values['excitation_start_s'], values['excitation_duration_s'],
        values['excitation_min_hz'], values['excitation_max_hz'],
        values['excitation_period_s'], values['excitation_lines'], period_s,
        values['duration_s'])


EXCITATION = Stage('loop_break_excitation', COMMANDED_TORQUE, (
    ParameterSpec('excitation_signal', NONE, 'loop-break excitation added to the commanded '
                  'torque at the plant input, before the actuator chain: none, multisine '
                  '(Schroeder-phased, whole periods) or chirp (logarithmic sweep); recorded on '
                  '/rlv/excitation_torque (docs/margins.md)', choices=SIGNALS),
    per_axis_row('excitation_amplitude_Nm', 0.0, 'excitation peak, N m (0: that axis is not '
                 'excited)', 1.0e8),
    ParameterSpec('excitation_start_s', 0.0, 'excitation window start, s', minimum=0.0,
                  maximum=MAX_DURATION_S),
    ParameterSpec('excitation_duration_s', 20.0, 'excitation window length, s (multisine: a '
                  f'whole number >= {MIN_PERIODS} of periods)', minimum=0.0,
                  maximum=MAX_DURATION_S),
    ParameterSpec('excitation_min_hz', 0.2, 'lowest excitation frequency, Hz (multisine: >= '
                  '1/excitation_period_s)', minimum=1.0e-3, maximum=5.0e3),
    ParameterSpec('excitation_max_hz', 40.0, 'highest excitation frequency, Hz (<= half the '
                  'control rate)', minimum=1.0e-3, maximum=5.0e3),
    ParameterSpec('excitation_period_s', MAX_PERIOD_S, 'multisine period, s (a whole number '
                  'of control periods; its lines are harmonics of 1/period)', minimum=0.01,
                  maximum=MAX_PERIOD_S),
    ParameterSpec('excitation_lines', 60, 'multisine: log-spaced lines asked over min..max '
                  '(lines on the same harmonic count once)', minimum=1, maximum=MAX_LINES),
), _excitation)
