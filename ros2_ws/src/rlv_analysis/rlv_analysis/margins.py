"""Stability margins measured through the loop: the broken-loop response at the plant
input from a recorded loop-break excitation (no ROS; docs/margins.md).

The plant adds the excitation d_k to the controller's torque c_k at its input, u = c + d
(``rlv_plant.non_ideal.excitation``), and records d on /rlv/excitation_torque, in its
window only. At the plant input the loop is c = -L u, so, line by line of the multisine,

- the loop transfer L(jw) = -C(jw) U(jw)^-1 (per axis when one axis is excited: the loop at
  a time, the other loops closed; 3x3 from three runs, one axis excited in each);
- the sensitivity S = U D^-1 and the complementary sensitivity T = -C D^-1 (S + T = I);
- the coherence of c with u over the periods of the window (1: the response repeats
  exactly, as a linear loop's does; a line below ``MIN_COHERENCE`` is left out, counted).

The window's period is read from the excitation itself (its lines are harmonics of
1/period: the greatest common divisor of the window's DFT lines), the first period is
left out (the loop's transient to the excitation's start) and the rest are averaged. An
excitation that is not periodic (the chirp) is estimated by Welch cross spectra instead
(``sweep_response``).

The margins of a loop at a time are python-control's ``stability_margins`` on the
measured FRD (densified between the lines in log magnitude and phase), the delay margin
PM / w_gc (not returned by it), and the balanced disk margin
alpha = 1 / max |(S - T)/2| over the lines with its disk-based gain and phase margins
(Seiler, Packard, Gahinet, IEEE CSM 2020).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import coherence as coherence_of
from scipy.signal import csd

from rlv_analysis.run_data import read_stamped
from rlv_common import contract

MIN_COHERENCE = 0.8
AXES = ('roll', 'pitch', 'yaw')


@dataclass(frozen=True)
class RunResponse:
    """One excitation run's line spectra (lines x axes), averaged over its periods."""

    frequency_hz: np.ndarray          # (n,) the excitation's lines
    excitation: np.ndarray            # D (3, n) complex
    command: np.ndarray               # C (3, n)
    plant_input: np.ndarray           # U (3, n) = C + D
    coherence: np.ndarray             # (3, n) of c_i with u_i over the periods
    excited_axes: tuple[int, ...]
    period_s: float
    periods_used: int
    window_s: tuple[float, float]


def excitation_window(stamps_ns: list[int], period_ns: int) -> tuple[int, int]:
    """(first step, steps) of the recorded excitation; ValueError where it has a gap."""
    if not stamps_ns:
        raise ValueError('the recording holds no excitation (/rlv/excitation_torque): fly it '
                         'with plant.excitation_signal multisine')
    steps = [stamp // period_ns for stamp in stamps_ns]
    if steps != list(range(steps[0], steps[0] + len(steps))):
        raise ValueError('the recorded excitation has gaps: not one window')
    return steps[0], len(steps)


def harmonic_period(excitation: np.ndarray) -> tuple[int, np.ndarray]:
    """(periods in the window, the lines as DFT indices of one period) of a periodic
    excitation (window x 3): its lines are the window's DFT bins holding its power."""
    spectrum = np.fft.rfft(excitation, axis=0)
    power = np.sum(np.abs(spectrum) ** 2, axis=1)
    bins = np.flatnonzero(power > 1e-12 * power.max())
    bins = bins[bins > 0]
    if bins.size == 0:
        raise ValueError('the excitation has no line above DC')
    periods = int(np.gcd.reduce(bins))
    return periods, bins // periods


def run_response(stamped: dict[str, dict[int, tuple]], period_ns: int) -> RunResponse:
    """The line spectra of one run from its stamped series (``read_stamped``'s: the
    excitation and the torque command, keyed by the topics' names)."""
    excitation_by_stamp = stamped[contract.EXCITATION_TORQUE.name]
    command_by_stamp = stamped[contract.TORQUE_COMMAND.name]
    stamps = sorted(excitation_by_stamp)
    first, steps = excitation_window(stamps, period_ns)
    missing = [stamp for stamp in stamps if stamp not in command_by_stamp]
    if missing:
        raise ValueError(f'{len(missing)} excitation steps have no torque command '
                         f'(first at {missing[0] * 1e-9:.3f} s)')
    d = np.array([excitation_by_stamp[stamp] for stamp in stamps])
    c = np.array([command_by_stamp[stamp] for stamp in stamps])
    periods, lines = harmonic_period(d)
    if periods == 1:       # not periodic: a sweep
        return sweep_response(d, c, period_ns, (first, steps))
    if periods < 3:
        raise ValueError(f'the excitation window holds {periods} period(s): 3 or more are '
                         f'needed (the first is left out, the rest averaged)')
    samples = steps // periods
    period_s = samples * period_ns * 1e-9

    def per_period(signal):        # (periods - 1, 3, lines): the first period left out
        blocks = signal[samples:].reshape(periods - 1, samples, 3)
        return np.fft.rfft(blocks, axis=1)[:, lines, :].transpose(0, 2, 1)

    d_p, c_p = per_period(d), per_period(c)
    u_p = c_p + d_p
    cross = np.abs(np.sum(c_p * np.conj(u_p), axis=0)) ** 2
    auto = np.sum(np.abs(c_p) ** 2, axis=0) * np.sum(np.abs(u_p) ** 2, axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        coherence = np.where(auto > 0.0, cross / auto, 0.0)
    excited = tuple(int(axis) for axis in np.flatnonzero(np.any(d != 0.0, axis=0)))
    return RunResponse(lines / period_s, d_p.mean(axis=0), c_p.mean(axis=0),
                       u_p.mean(axis=0), coherence, excited, period_s, periods - 1,
                       (first * period_ns * 1e-9, (first + steps) * period_ns * 1e-9))


SWEEP_SEGMENT_S = 2.0      # Welch segments of a sweep: the line spacing (0.5 Hz)
SWEEP_BAND = 1e-3          # bins holding at least this share of the sweep's peak power


def sweep_response(d: np.ndarray, c: np.ndarray, period_ns: int, window: tuple[int, int]
                   ) -> RunResponse:
    """The response to a sweep (the chirp): Welch cross spectra over Hann segments of
    ``SWEEP_SEGMENT_S`` (half overlapping) referred to the excitation, so that -C/U, U/D and
    -C/D keep their meaning: C/D = P_dc / P_dd and U/D = P_du / P_dd (the H1 estimates
    from d, the known input); the coherence is c's with u, per axis, over the segments.
    The lines are the bins where the sweep put its power."""
    period_s = period_ns * 1e-9
    samples = int(round(SWEEP_SEGMENT_S / period_s))
    if d.shape[0] < 2 * samples:
        raise ValueError(f'the sweep lasts {d.shape[0] * period_s:g} s: at least '
                         f'{2 * SWEEP_SEGMENT_S:g} s are needed (Welch segments of '
                         f'{SWEEP_SEGMENT_S:g} s)')
    u = c + d
    excited = tuple(int(axis) for axis in np.flatnonzero(np.any(d != 0.0, axis=0)))
    reference = d[:, excited[0]]
    options = {'fs': 1.0 / period_s, 'nperseg': samples, 'axis': 0}
    frequency_hz, p_dd = csd(reference, reference, **options)
    p_dc = np.stack([csd(reference, c[:, axis], **options)[1] for axis in range(3)])
    p_du = np.stack([csd(reference, u[:, axis], **options)[1] for axis in range(3)])
    p_dx = np.stack([csd(reference, d[:, axis], **options)[1] for axis in range(3)])
    coherence = np.stack([coherence_of(u[:, axis], c[:, axis], **options)[1]
                          for axis in range(3)])
    band = (np.abs(p_dd) >= SWEEP_BAND * np.abs(p_dd).max()) & (frequency_hz > 0.0)
    return RunResponse(frequency_hz[band], p_dx[:, band], p_dc[:, band], p_du[:, band],
                       coherence[:, band], excited, SWEEP_SEGMENT_S,
                       2 * d.shape[0] // samples - 1,
                       (window[0] * period_s, (window[0] + window[1]) * period_s))


def recorded_response(path: str) -> RunResponse:
    """``run_response`` of a recorded run (run directory, bag directory or .mcap): the
    control period is the torque commands' step."""
    topics = (contract.EXCITATION_TORQUE, contract.TORQUE_COMMAND)
    stamped, _ = read_stamped(path, topics)
    stamps = np.array(sorted(stamped[contract.TORQUE_COMMAND.name]), dtype=np.int64)
    if stamps.size < 2:
        raise ValueError(f'{path}: too few torque commands for a response')
    return run_response(stamped, int(np.min(np.diff(stamps))))


def loop_at_a_time(response: RunResponse, axis: int) -> np.ndarray:
    """l_i = -C_i / U_i of the run that excites ``axis`` (the other loops closed)."""
    return -response.command[axis] / response.plant_input[axis]


def loop_matrix(responses: list[RunResponse]) -> dict[str, np.ndarray]:
    """The 3x3 L = -C U^-1, S = U D^-1, T = -C D^-1 per line (n, 3, 3) from three runs
    whose excitations are independent (one axis each); the runs share their lines."""
    if len(responses) != 3:
        raise ValueError('the 3x3 response needs three runs')
    grid = responses[0].frequency_hz
    if any(not np.array_equal(run.frequency_hz, grid) for run in responses):
        raise ValueError('the three runs do not share their lines')
    stack = {name: np.stack([getattr(run, name) for run in responses], axis=-1)
             .transpose(1, 0, 2) for name in ('excitation', 'command', 'plant_input')}
    d, c, u = stack['excitation'], stack['command'], stack['plant_input']
    return {'frequency_hz': grid, 'L': -c @ np.linalg.inv(u),
            'S': u @ np.linalg.inv(d), 'T': -c @ np.linalg.inv(d)}


@dataclass
class Margins:
    """The margins of one loop, as the report and margins.json state them."""

    lower_gain_margin_db: float | None      # the gain reduction to instability (negative)
    upper_gain_margin_db: float | None      # the gain increase to instability
    lower_gain_crossover_hz: float | None
    upper_gain_crossover_hz: float | None
    phase_margin_deg: float | None
    gain_crossover_hz: float | None         # where the worst phase margin is read
    delay_margin_s: float | None
    delay_margin_steps: float | None
    disk_margin: float | None               # balanced (skew 0) alpha
    disk_gain_margin_db: float | None
    disk_phase_margin_deg: float | None
    disk_margin_hz: float | None
    lines_used: int = 0
    lines_left_out: int = 0
    crossovers_hz: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def disk_margin_of(balanced: np.ndarray) -> tuple[float, float, float, int]:
    """(alpha, disk gain margin dB, disk phase margin deg, index of the worst line) from
    |(S - T)/2| per line (skew 0: the disk of gains [(2-a)/(2+a), (2+a)/(2-a)], phases
    +-2 atan(a/2))."""
    worst = int(np.argmax(balanced))
    alpha = 1.0 / float(balanced[worst])
    gain_db = (20.0 * math.log10((2.0 + alpha) / (2.0 - alpha)) if alpha < 2.0
               else math.inf)
    return alpha, gain_db, math.degrees(2.0 * math.atan(alpha / 2.0)), worst


DENSE_POINTS = 500       # past 400 the margins move by < 1e-7 (and cost grows)


def dense_grid(omega: np.ndarray) -> np.ndarray:
    return np.geomspace(omega[0], omega[-1], DENSE_POINTS)


def densified(omega: np.ndarray, response: np.ndarray) -> np.ndarray:
    """The response between the lines: cubic splines of log |L| and the unwrapped phase over
    log w, nearly straight for a rational loop where the real and imaginary parts are not
    (python-control's own FRD spline runs through those: 0.6 dB off a triple integrator's
    lower gain margin on the 0.2 Hz grid)."""
    log_omega = np.log(omega)
    magnitude = CubicSpline(log_omega, np.log(np.abs(response)))
    phase = CubicSpline(log_omega, np.unwrap(np.angle(response)))
    fine = np.log(dense_grid(omega))
    return np.exp(magnitude(fine) + 1j * phase(fine))


def margins_of(frequency_hz: np.ndarray, loop: np.ndarray, coherence: np.ndarray,
               control_period_s: float, sensitivity: np.ndarray | None = None) -> Margins:
    """The margins of one loop from its lines (those with coherence >= MIN_COHERENCE).

    ``sensitivity``: the measured S of the loop (default 1 / (1 + L) of the same lines)."""
    used = coherence >= MIN_COHERENCE
    omega = 2.0 * math.pi * frequency_hz[used]
    response = loop[used]
    if omega.size < 4:
        raise ValueError(f'{int(used.sum())} line(s) with coherence >= {MIN_COHERENCE}: too '
                         f'few for the margins')
    frd = control.FRD(densified(omega, response), dense_grid(omega))
    gm, pm, _, w_180, w_c, _ = control.stability_margins(frd, returnall=True)
    gm, pm = np.atleast_1d(gm), np.atleast_1d(pm)
    w_180, w_c = np.atleast_1d(w_180), np.atleast_1d(w_c)
    lower = [(g, w) for g, w in zip(gm, w_180) if g < 1.0]
    upper = [(g, w) for g, w in zip(gm, w_180) if g > 1.0]
    low = max(lower, key=lambda item: item[0]) if lower else None
    high = min(upper, key=lambda item: item[0]) if upper else None
    phase = delay = crossover = None
    if pm.size:
        worst = int(np.argmin(np.abs(pm)))
        phase, crossover = float(pm[worst]), float(w_c[worst])
        delays = [math.radians(p) / w if p > 0.0 else 0.0 for p, w in zip(pm, w_c)]
        delay = float(min(delays))
    s = (1.0 / (1.0 + loop) if sensitivity is None else sensitivity)[used]
    alpha, disk_gain_db, disk_phase_deg, at = disk_margin_of(np.abs(s - 0.5))

    def db(gain):
        return None if gain is None else 20.0 * math.log10(gain[0])

    def hz(item):
        return None if item is None else float(item[1]) / (2.0 * math.pi)

    return Margins(
        lower_gain_margin_db=db(low), upper_gain_margin_db=db(high),
        lower_gain_crossover_hz=hz(low), upper_gain_crossover_hz=hz(high),
        phase_margin_deg=phase,
        gain_crossover_hz=None if crossover is None else crossover / (2.0 * math.pi),
        delay_margin_s=delay,
        delay_margin_steps=None if delay is None else delay / control_period_s,
        disk_margin=alpha, disk_gain_margin_db=disk_gain_db,
        disk_phase_margin_deg=disk_phase_deg, disk_margin_hz=float(frequency_hz[used][at]),
        lines_used=int(used.sum()), lines_left_out=int((~used).sum()),
        crossovers_hz=[float(w) / (2.0 * math.pi) for w in w_c])


def axis_margins(response: RunResponse, axis: int, control_period_s: float) -> Margins:
    """The loop-at-a-time margins of ``axis`` from the run that excites it, its S the
    measured U_i / D_i."""
    return margins_of(response.frequency_hz, loop_at_a_time(response, axis),
                      response.coherence[axis], control_period_s,
                      response.plant_input[axis] / response.excitation[axis])


def multiloop_disk_margin(matrices: dict[str, np.ndarray]) -> dict:
    """The balanced disk margin for simultaneous variations in all three loops, bounded
    by the largest singular value of (S - T)/2 per line (a full-block bound: at most the
    structured, diagonal one)."""
    balanced = np.linalg.norm((matrices['S'] - matrices['T']) / 2.0, ord=2, axis=(1, 2))
    alpha, gain_db, phase_deg, at = disk_margin_of(balanced)
    return {'disk_margin': alpha, 'disk_gain_margin_db': gain_db,
            'disk_phase_margin_deg': phase_deg,
            'disk_margin_hz': float(matrices['frequency_hz'][at])}
