"""Run metrics with one definition everywhere (docs/design.md §7 (Metrics); no ROS).

All inputs are numpy arrays sampled at the control steps: time in s, angles
in rad, torques in N m. Reported angles are in degrees (named ``_deg``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CHANNELS = ('alpha', 'beta', 'sigma')
AXES = ('roll', 'pitch', 'yaw')
SETTLING_BAND_DEG = 0.2
TRACKING_START_S = 8.0
TRACKING_BOUND_DEG = 0.5
MANEUVER_MARGIN_S = 2.0       # after a command transition the error may still be decaying
OSCILLATION_CUTOFF_HZ = 1.0   # steady-state oscillation: content below this is the guidance's
OSCILLATION_AFTER_SETTLING_S = 1.0
OSCILLATION_EDGE_S = 1.0     # left out at each end of a window: the high-pass's edge transient
OSCILLATION_MIN_WINDOW_S = 3.0   # at least one period at the cutoff between the two edges
HIGH_PASS_ORDER = 4


@dataclass
class RunSeries:
    time_s: np.ndarray               # (n,)
    attitude_rad: np.ndarray         # (n, 3)
    command_rad: np.ndarray          # (n, 3)
    torque_command_Nm: np.ndarray    # (n, 3)
    applied_torque_Nm: np.ndarray    # (n, 3)
    body_rate_radps: np.ndarray | None = None


def maneuver_mask(time_s: np.ndarray, command_rad: np.ndarray,
                  margin_s: float = MANEUVER_MARGIN_S) -> np.ndarray:
    """True where any command channel is changing, or changed less than margin_s ago."""
    changing = np.zeros(time_s.size, dtype=bool)
    if time_s.size > 1:
        moving = np.any(np.abs(np.diff(command_rad, axis=0)) > 1e-12, axis=1)
        changing[1:] |= moving
        changing[:-1] |= moving
    mask = changing.copy()
    for index in np.flatnonzero(changing):
        mask |= (time_s >= time_s[index]) & (time_s <= time_s[index] + margin_s)
    return mask


def first_maneuver_time(time_s: np.ndarray, command_rad: np.ndarray) -> float:
    """Time the command first departs from its initial value (run end if never)."""
    departed = np.any(np.abs(command_rad - command_rad[0]) > 1e-12, axis=1)
    indices = np.flatnonzero(departed)
    return float(time_s[indices[0] - 1]) if indices.size else float(time_s[-1])


def settling_times(time_s: np.ndarray, error_rad: np.ndarray, window_end_s: float,
                   band_deg: float = SETTLING_BAND_DEG) -> list[float | None]:
    """Per channel: last time the error leaves the band before ``window_end_s``.

    0.0 if it never leaves; None if it is outside the band at the window end.
    """
    band = math.radians(band_deg)
    inside_window = time_s <= window_end_s
    result = []
    for axis in range(error_rad.shape[1]):
        outside = np.abs(error_rad[inside_window, axis]) > band
        if not outside.any():
            result.append(0.0)
        elif outside[-1]:
            result.append(None)
        else:
            last_outside = np.flatnonzero(outside)[-1]
            result.append(float(time_s[inside_window][last_outside + 1]))
    return result


def total_variation_per_s(time_s: np.ndarray, signal: np.ndarray) -> np.ndarray:
    """Chattering index: sum |u_{k+1} - u_k| per second of run, per column."""
    duration = time_s[-1] - time_s[0]
    if duration <= 0:
        return np.zeros(signal.shape[1])
    return np.sum(np.abs(np.diff(signal, axis=0)), axis=0) / duration


def percent_of(value: float | None, limit: float | None) -> float | None:
    return None if value is None or limit is None else 100.0 * value / limit


def steady_windows(time_s: np.ndarray, command_rad: np.ndarray,
                   settled_s: float | None) -> list[tuple[float, float]]:
    """The steady state: from settling + 1 s to the first maneuver, and between maneuvers
    (each maneuver plus the MANEUVER_MARGIN_S after it left out); stretches shorter than
    OSCILLATION_MIN_WINDOW_S are dropped. None settled: no window."""
    if settled_s is None or time_s.size < 2:
        return []
    quiet = ~maneuver_mask(time_s, command_rad) & (
        time_s >= settled_s + OSCILLATION_AFTER_SETTLING_S)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], quiet.astype(int), [0]))))
    windows = [(float(time_s[a]), float(time_s[b - 1])) for a, b in zip(edges[::2], edges[1::2])]
    return [w for w in windows if w[1] - w[0] >= OSCILLATION_MIN_WINDOW_S]


def high_passed(time_s: np.ndarray, signal: np.ndarray,
                cutoff_Hz: float = OSCILLATION_CUTOFF_HZ) -> tuple[np.ndarray, np.ndarray]:
    """``signal`` (n, k) less its content below cutoff_Hz, and each column's dominant
    frequency above it (Hz). A 4th-order Butterworth high-pass run forwards and backwards
    (zero phase, 8th-order roll-off: a 0.3 Hz swing passes at 7e-5) on the signal less
    its linear trend; zeroing FFT bins instead would leak a slow swing that is not
    periodic in the window into every bin."""
    from scipy.signal import (  # analysis only; keeps the import light
        butter,
        sosfiltfilt,
    )
    period_s = float(np.median(np.diff(time_s)))
    sos = butter(HIGH_PASS_ORDER, cutoff_Hz, btype='highpass', fs=1.0 / period_s, output='sos')
    centred = time_s - time_s.mean()
    design = np.stack((np.ones_like(centred), centred), axis=1)
    trend, *_ = np.linalg.lstsq(design, signal, rcond=None)
    fast = sosfiltfilt(sos, signal - design @ trend, axis=0)
    spectrum = np.abs(np.fft.rfft(fast, axis=0))
    frequency = np.fft.rfftfreq(time_s.size, period_s)
    return fast, frequency[np.argmax(spectrum, axis=0)]


def steady_oscillation(time_s: np.ndarray, torque_Nm: np.ndarray,
                       windows: list[tuple[float, float]]) -> dict:
    """Steady-state torque oscillation per axis: the largest peak-to-peak, over the
    windows (less OSCILLATION_EDGE_S at each end), of the torque less its content below
    OSCILLATION_CUTOFF_HZ (N m), and the
    dominant frequency (Hz) in that window. None without a window."""
    pp = np.full(torque_Nm.shape[1], np.nan)
    dominant = np.full(torque_Nm.shape[1], np.nan)
    for start, end in windows:
        inside = (time_s >= start) & (time_s <= end)
        fast, peak_Hz = high_passed(time_s[inside], torque_Nm[inside])
        kept = fast[(time_s[inside] >= start + OSCILLATION_EDGE_S)
                    & (time_s[inside] <= end - OSCILLATION_EDGE_S)]
        window_pp = kept.max(axis=0) - kept.min(axis=0)
        larger = ~(window_pp <= pp)
        pp = np.where(larger, window_pp, pp)
        dominant = np.where(larger, peak_Hz, dominant)
    return {'pp_Nm': [None if np.isnan(v) else float(v) for v in pp],
            'frequency_Hz': [None if np.isnan(v) else float(v) for v in dominant]}


def compute_metrics(series: RunSeries, torque_limit_Nm: np.ndarray | None = None) -> dict:
    """Every metric of docs/design.md §7 (Metrics) as a JSON-ready dict."""
    time_s = series.time_s
    error = series.attitude_rad - series.command_rad
    error_deg = np.degrees(error)
    period_s = float(np.median(np.diff(time_s))) if time_s.size > 1 else 0.0
    window_end = first_maneuver_time(time_s, series.command_rad)
    settle = settling_times(time_s, error, window_end)
    after_start = time_s >= TRACKING_START_S
    quiet = after_start & ~maneuver_mask(time_s, series.command_rad)
    channels = {}
    for axis, name in enumerate(CHANNELS):
        abs_err = np.abs(error_deg[:, axis])
        settled_at = settle[axis]
        steady = None
        if settled_at is not None:
            steady_mask = (time_s >= settled_at) & (time_s <= window_end)
            if steady_mask.any():
                steady = {'rms_deg': float(np.sqrt(np.mean(error_deg[steady_mask, axis] ** 2))),
                          'max_deg': float(abs_err[steady_mask].max())}
        channels[name] = {
            'settling_time_s': settled_at,
            'max_abs_error_deg': float(abs_err.max()),
            'max_abs_error_after_8s_deg': float(abs_err[after_start].max())
            if after_start.any() else None,
            'max_abs_error_after_8s_outside_maneuvers_deg': float(abs_err[quiet].max())
            if quiet.any() else None,
            'steady_error': steady,
        }
    saturated = np.abs(series.torque_command_Nm - series.applied_torque_Nm) > 1e-9 * (
        1.0 + np.abs(series.torque_command_Nm))
    saturation_times = saturated.sum(axis=0) * period_s
    last_saturated = [float(time_s[np.flatnonzero(saturated[:, axis])[-1]])
                      if saturated[:, axis].any() else None for axis in range(3)]
    variation = total_variation_per_s(time_s, series.torque_command_Nm)
    settled = None if any(v is None for v in settle) else max(settle)
    windows = steady_windows(time_s, series.command_rad, settled)
    oscillation = steady_oscillation(time_s, series.torque_command_Nm, windows)
    limits = [None] * 3 if torque_limit_Nm is None else [float(v) for v in torque_limit_Nm]
    energy = float(np.sum(np.sum(series.applied_torque_Nm ** 2, axis=1)) * period_s)
    after = [channels[name]['max_abs_error_after_8s_deg'] for name in CHANNELS]
    after_quiet = [channels[name]['max_abs_error_after_8s_outside_maneuvers_deg']
                   for name in CHANNELS]
    return {
        'samples': int(time_s.size),
        'duration_s': float(time_s[-1] - time_s[0]) if time_s.size else 0.0,
        'control_period_s': period_s,
        'settling_window_end_s': window_end,
        'channels': channels,
        'torque': {
            axis_name: {
                'peak_command_Nm': float(np.abs(series.torque_command_Nm[:, axis]).max()),
                'peak_applied_Nm': float(np.abs(series.applied_torque_Nm[:, axis]).max()),
                'time_in_saturation_s': float(saturation_times[axis]),
                'last_saturated_s': last_saturated[axis],
                'total_variation_per_s_Nm': float(variation[axis]),
                'steady_oscillation_pp_Nm': oscillation['pp_Nm'][axis],
                'steady_oscillation_percent_of_limit': percent_of(
                    oscillation['pp_Nm'][axis], limits[axis]),
                'steady_oscillation_frequency_Hz': oscillation['frequency_Hz'][axis],
            } for axis, axis_name in enumerate(AXES)},
        'steady_oscillation': {'cutoff_Hz': OSCILLATION_CUTOFF_HZ,
                               'windows_s': [list(w) for w in windows]},
        'torque_limit_Nm': (None if torque_limit_Nm is None
                            else [float(v) for v in torque_limit_Nm]),
        'control_energy_N2m2s': energy,
        'tracking': {
            'bound_deg': TRACKING_BOUND_DEG,
            'from_s': TRACKING_START_S,
            'ok_outside_maneuvers': all(v is not None and v < TRACKING_BOUND_DEG
                                        for v in after_quiet),
            'ok_everywhere': all(v is not None and v < TRACKING_BOUND_DEG for v in after),
        },
    }
