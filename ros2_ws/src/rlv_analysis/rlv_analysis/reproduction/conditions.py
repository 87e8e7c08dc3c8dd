"""The paper's stability conditions, checked against the scenario that was flown (no ROS).

Each theorem of the seed rests on assumptions: bounded disturbance (Assumption 1), a
lumped uncertainty the switching gain dominates (Assumptions 3, 5, 8), a saturation degree
bounded away from zero whose inverse beta_hat must reach (Assumption 7), a command filter
whose input has a bounded derivative (section 3.2, conditions (1)-(2)), Levant
differentiators whose constant L bounds the differentiated signal's second derivative
(Remark 10), and terminal exponents q/p of positive odd integers below 1. For each, the
functions below compute what the scenario requires - from its disturbance, the true and
the nominal inertia, the torque limit and the recorded run - and ``law_conditions`` sets
it beside the shipped gain (or the recorded adaptive estimate that must reach it). The rows
of a recorded run are ``condition_rows.law_conditions``.

Conditions on a run's signals are judged in time (``judged_in_time``): at each sample, what
the run requires then against what the law brings then, reported as the share of the run
where it holds and the instant of least margin (a theorem needs it at every instant); the
lumped uncertainty is exact, from the true model:
    Delta(t) = J^-1 (u + d - omega x J omega) - J0^-1 (u - omega x J0 omega)   (rad/s^2),
the part of omega' the controller's model J0 does not predict. With J = (1 + s) J0 it is
J0^-1 (d - s u) / (1 + s), which ``lumped_bound`` bounds for |d_i| <= d_max, |u_i| <= u_max.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DISTURBANCE_PERIODS_S = (125.0, 250.0)    # the reference sinusoid's (rlv_plant.injections)
TRANSIENT_S = 4.0                         # "after the transient" column: t >= this
FILTER_START_S = 0.5    # the rate filter starts at rest at the measured rate, not at omega_c


@dataclass
class Condition:
    law: str
    assumption: str       # where the seed states it
    requirement: str      # what must hold
    required: float | None       # what the scenario requires (units in ``unit``)
    available: float | None      # what the law brings (gain, estimate, constant)
    unit: str
    holds: bool | None           # None: not computable from this run
    note: str = ''
    share: float | None = None   # fraction of the run's samples where it holds (judged in
                                 # time); None for a condition on constants only


# ------------------------------------------------------------------ pure computations
def reference_disturbance_bound(amplitude_Nm: float) -> tuple[float, float]:
    """Bounds of |d_i| and |d_i'| for d = A (1 + sin(pi t / 125 + phi) + sin(pi t / 250 + phi))
    valid for every t and phase: 3A and A pi (1/125 + 1/250)."""
    first, second = DISTURBANCE_PERIODS_S
    return 3.0 * abs(amplitude_Nm), abs(amplitude_Nm) * math.pi * (1.0 / first + 1.0 / second)


def lumped_uncertainty(nominal_kgm2, true_kgm2, torque_Nm, disturbance_Nm, rate_radps):
    """Delta(t) per sample, (n, 3) rad/s^2 (module docstring)."""
    J0, J = np.asarray(nominal_kgm2, float), np.asarray(true_kgm2, float)
    u, d, w = (np.asarray(a, float) for a in (torque_Nm, disturbance_Nm, rate_radps))
    true = np.linalg.solve(J, (u + d - np.cross(w, w @ J.T)).T).T
    nominal = np.linalg.solve(J0, (u - np.cross(w, w @ J0.T)).T).T
    return true - nominal


def lumped_bound(nominal_kgm2, error_scale: float, disturbance_max_Nm: float,
                 torque_max_Nm: float) -> np.ndarray:
    """Per axis, sup |J0^-1 (d - s u)_i| / (1 + s) over |d_j| <= d_max, |u_j| <= u_max."""
    inverse = np.abs(np.linalg.inv(np.asarray(nominal_kgm2, float)))
    return inverse @ np.full(3, disturbance_max_Nm + abs(error_scale) * torque_max_Nm) / (
        1.0 + error_scale)


def derivative(time_s, values) -> np.ndarray:
    """d values / dt by central differences (one-sided at the ends)."""
    return np.gradient(np.asarray(values, float), np.asarray(time_s, float), axis=0)


def filter_error_gain(natural_frequency_radps: float, damping: float) -> float:
    """||g||_1 of the second-order filter's error response: omega_c - x1 = g * omega_c', so
    sup |omega_c - x1| <= ||g||_1 sup |omega_c'| (zero initial error). g(t) = 1 - step(t);
    2 zeta / w for zeta >= 1, more with overshoot."""
    w, zeta = float(natural_frequency_radps), float(damping)
    t = np.linspace(0.0, 40.0 / (zeta * w) if zeta < 1.0 else 40.0 * zeta / w, 200001)
    if zeta < 1.0:
        wd = w * math.sqrt(1.0 - zeta * zeta)
        g = np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    elif zeta == 1.0:
        g = np.exp(-w * t) * (1.0 + w * t)
    else:
        root = math.sqrt(zeta * zeta - 1.0)
        fast, slow = -w * (zeta + root), -w * (zeta - root)
        g = (fast * np.exp(slow * t) - slow * np.exp(fast * t)) / (fast - slow)
    return float(np.trapezoid(np.abs(g), t))


def odd_ratio(q: int, p: int) -> bool:
    """q/p of positive odd integers with q < p (the fast terminal manifolds' exponent)."""
    return q > 0 and p > 0 and q % 2 == 1 and p % 2 == 1 and q < p


# ------------------------------------------------------------------ from a recorded run
def shown(value) -> str:
    """A number in a note ('—' where the run has none)."""
    return '—' if value is None else f'{value:.3g}'


def peak(values) -> float | None:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else None


def judged_in_time(law: str, assumption: str, requirement: str, time_s, required_t,
                   available_t, unit: str, note: str) -> Condition:
    """A condition that must hold at every instant, judged at each sample: what the run
    requires then against what the law brings then (both (n,) series; NaN: not known at
    that sample). The row shows the instant of least margin and the share of the run's
    samples where it holds; it holds only if that share is 1."""
    required_t = np.broadcast_to(np.asarray(required_t, float), np.shape(time_s))
    available_t = np.broadcast_to(np.asarray(available_t, float), np.shape(time_s))
    known = np.isfinite(required_t) & np.isfinite(available_t)
    if not known.any():
        return Condition(law, assumption, requirement, None, None, unit, None, note)
    margin = np.where(known, available_t - required_t, np.inf)
    worst = int(np.argmin(margin))
    share = float(np.mean(margin[known] >= 0.0))
    return Condition(law, assumption, requirement, float(required_t[worst]),
                     float(available_t[worst]), unit, share == 1.0,
                     f'least margin at t = {float(time_s[worst]):.2f} s; ' + note, share)


def switching_gain(gain, estimate_t) -> np.ndarray:
    """What a switching term brings at each sample: the fixed gain (its smallest axis)
    plus the adaptive estimate then."""
    return min(gain) + np.asarray(estimate_t, float)


def attitude_kinematics(attitude_rad, vector) -> np.ndarray:
    """R(alpha, beta) v per sample, (n, 3): the control-oriented model's
    [alpha', beta', sigma'] = R omega (rlv_plant.six_dof.rotational_rates' matrix)."""
    alpha, beta = attitude_rad[:, 0], attitude_rad[:, 1]
    v = np.asarray(vector, float)
    return np.stack([
        -np.cos(alpha) * np.tan(beta) * v[:, 0] + v[:, 1] - np.sin(alpha) * np.tan(beta) * v[:, 2],
        np.sin(alpha) * v[:, 0] - np.cos(alpha) * v[:, 2],
        (np.cos(alpha) * v[:, 0] + np.sin(alpha) * v[:, 2]) / np.cos(beta)], axis=1)


def model_simplification(attitude_rate_radps, attitude_rad, body_rate_radps) -> np.ndarray:
    """Delta_Omega per sample, (n, 3) rad/s: the true attitude rate less the
    control-oriented model's R omega (the seed's \"uncertainties induced by model
    simplification\": the velocity frame's turn by lift, gravity and the Earth)."""
    return np.asarray(attitude_rate_radps, float) - attitude_kinematics(attitude_rad,
                                                                        body_rate_radps)


def conditions_table(rows: list[Condition]) -> list[str]:
    """Markdown, one row per condition of one run."""
    def number(value) -> str:
        return '—' if value is None else f'{value:.3g}'

    def escaped(text: str) -> str:
        return text.replace('|', '\\|')
    lines = ['| assumption | what must hold | required (least-margin instant) | the law '
             'brings (same instant) | unit | holds | share of the run | how |',
             '|---|---|---:|---:|---|---|---:|---|']
    for row in rows:
        verdict = {True: 'yes', False: '**no**', None: '—'}[row.holds]
        share = '—' if row.share is None else f'{100.0 * row.share:.1f} %'
        lines.append(f'| {row.assumption} | {escaped(row.requirement)} | '
                     f'{number(row.required)} | {number(row.available)} | {row.unit} | '
                     f'{verdict} | {share} | {escaped(row.note)} |')
    return lines
