"""The paper's stability conditions, checked against the scenario that was flown (no ROS).

Each theorem of the seed rests on assumptions: bounded disturbance (Assumption 1), a
lumped uncertainty the switching gain dominates (Assumptions 3, 5, 8), a saturation degree
bounded away from zero whose inverse beta_hat must reach (Assumption 7), a command filter
whose input has a bounded derivative (section 3.2, conditions (1)-(2)), Levant
differentiators whose constant L bounds the differentiated signal's second derivative
(Remark 10), and terminal exponents q/p of positive odd integers below 1. For each, the
functions below compute what the scenario requires - from its disturbance, the true and
the nominal inertia, the torque limit and the recorded run - and ``law_conditions`` sets
it beside the shipped gain (or the recorded adaptive estimate that must reach it).

The required bounds are computed along the recorded run (the conditions must hold at
every instant of it); the lumped uncertainty is exact, from the true model:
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
def _g(value) -> str:
    """A number in a note ('—' where the run has none)."""
    return '—' if value is None else f'{value:.3g}'


def _peak(values) -> float | None:
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else None


def dominated(law: str, assumption: str, requirement: str, required, gain, estimate,
              unit: str, note: str) -> Condition:
    """A switching-gain condition: the fixed gain (its smallest axis) plus the adaptive
    estimate's peak must reach what the scenario requires."""
    available = None if estimate is None else min(gain) + estimate
    return Condition(law, assumption, requirement, required, available, unit,
                     None if required is None or available is None else available >= required,
                     note)


def _true_inertia(plant: dict) -> np.ndarray:
    from rlv_plant.injections import true_inertia
    return true_inertia(np.array(plant['nominal_inertia_kgm2']).reshape(3, 3),
                        plant['inertia_error_scale'],
                        np.array(plant['inertia_error_matrix_kgm2']).reshape(3, 3),
                        plant['inertia_perturbation'])


def law_conditions(run) -> list[Condition]:
    """Every condition of the run's law (ABFTSMC or CABFTSMC) for the scenario it flew."""
    record = run.record
    nodes = record.settings.nodes
    plant, gains = nodes['plant'], nodes['controller']
    law = gains['controller']
    series, extras = record.series, record.extras
    t = series.time_s
    J0 = np.array(gains['nominal_inertia_kgm2']).reshape(3, 3)
    J = _true_inertia(plant)
    disturbance = extras.get('disturbance')
    rows: list[Condition] = []

    # Assumption 1: the disturbance and its rate are bounded by known constants.
    if plant['disturbance_model'] == 'reference_sinusoid':
        d_sup, d_rate_sup = reference_disturbance_bound(plant['disturbance_amplitude_Nm'])
        note = 'd̄ = 3A bounds A (1 + sin(πt/125 + φ) + sin(πt/250 + φ)) for every t'
    else:
        d_sup = _peak(np.abs(disturbance)) if disturbance is not None else None
        d_rate_sup = (_peak(np.abs(derivative(t, disturbance))) if disturbance is not None
                      else None)
        note = f'{plant["disturbance_model"]}: the recorded maximum'
    rows.append(Condition(law, 'Assumption 1', '|d_i| ≤ d̄, |ḋ_i| bounded, both known',
                          d_sup, None, 'N m', d_sup is not None and math.isfinite(d_sup),
                          note + (f'; |ḋ_i| ≤ {d_rate_sup:.3g} N m/s' if d_rate_sup else '')))

    # Assumptions 5 / 8: the lumped uncertainty the inner switching gain must dominate.
    delta = (lumped_uncertainty(J0, J, series.applied_torque_Nm, disturbance,
                                series.body_rate_radps)
             if disturbance is not None and series.body_rate_radps is not None else None)
    estimates = extras.get('adaptive_estimates')
    limit = gains.get('torque_limit_Nm')
    scale = plant['inertia_error_scale']
    if law == 'cabftsmc':
        required = _peak(np.abs(delta)) if delta is not None else None
        bound = float(lumped_bound(J0, scale, d_sup, limit).max()) if d_sup else None
        rho3 = _peak(estimates[:, 1]) if estimates is not None else None
        rows.append(dominated(
            law, 'Assumption 8', 'k3 + ρ̂3 ≥ ρ3 ≥ |Δ_i| (the lumped uncertainty of ė2)',
            required, gains['k3'], rho3, 'rad/s²',
            f'Δ from the true inertia (J = J0 (1 {scale:+g})), the applied torque and d along '
            f'the run; worst case with |u_i| ≤ {limit:.3g} N m: {_g(bound)} rad/s²; '
            f'k3 = {min(gains["k3"]):g}, ρ̂3 peak {_g(rho3)}'))
        theta = extras.get('saturation_degree')
        theta_min = (float(np.nanmin(theta)) if theta is not None and np.isfinite(theta).any()
                     else None)
        beta = _peak(estimates[:, 2]) if estimates is not None else None
        rows.append(Condition(
            law, 'Assumption 7', 'β̂ reaches 1/ϑ_min (ϑ_min ≤ ϑ_i = min(1, u_max/|u_i|))',
            None if theta_min is None else 1.0 / theta_min, beta, '-',
            None if theta_min is None or beta is None else beta * theta_min >= 1.0,
            f'ϑ_min {_g(theta_min)} from the recorded saturation degree; β̂ peak {_g(beta)}'))
    else:
        required = (_peak(np.abs(derivative(t, delta))) if delta is not None else None)
        rho2 = _peak(estimates[:, 1]) if estimates is not None else None
        rows.append(dominated(
            law, 'Assumption 5', 'k2 + ρ̂2 ≥ ρ2 ≥ |Δ̇_i| (u_n integrates the switching term)',
            required, gains['k2'], rho2, 'rad/s³',
            f'Δ̇ along the run (no limit: the law\'s own torque); k2 = {min(gains["k2"]):g}, '
            f'ρ̂2 peak {_g(rho2)}'))

    # Assumption 3: the outer switching gain must dominate what reaches s1 from the rate
    # loop, R (omega - omega_c), and its rate (omega_n integrates the switching term).
    rate_command = extras.get('rate_command')
    if rate_command is not None and series.body_rate_radps is not None:
        alpha, beta_angle = series.attitude_rad[:, 0], series.attitude_rad[:, 1]
        mismatch = series.body_rate_radps - rate_command
        outer = np.stack([
            -np.cos(alpha) * np.tan(beta_angle) * mismatch[:, 0] + mismatch[:, 1]
            - np.sin(alpha) * np.tan(beta_angle) * mismatch[:, 2],
            np.sin(alpha) * mismatch[:, 0] - np.cos(alpha) * mismatch[:, 2],
            (np.cos(alpha) * mismatch[:, 0] + np.sin(alpha) * mismatch[:, 2])
            / np.cos(beta_angle)], axis=1)
        rate = np.abs(derivative(t, outer))
        required = _peak(rate)
        steady = _peak(rate[t >= TRANSIENT_S])
        rho1 = _peak(estimates[:, 0]) if estimates is not None else None
        rows.append(dominated(
            law, 'Assumption 3', 'k1 + ρ̂1 ≥ ρ1 ≥ |d/dt R (ω − ω_c)| (the seed assumes ω = ω_c)',
            required, gains['k1'], rho1, 'rad/s²',
            f'after {TRANSIENT_S:g} s: {_g(steady)} rad/s²; k1 = {min(gains["k1"]):g}, '
            f'ρ̂1 peak {_g(rho1)}'))

    # Section 3.2 (1)-(2): omega_c' bounded; the filter error then lies in a known set.
    error_gain = filter_error_gain(gains['rate_filter_natural_frequency_radps'],
                                   gains['rate_filter_damping'])
    s2 = extras.get('s2')
    if rate_command is not None and law == 'cabftsmc' and s2 is not None:
        later = t >= FILTER_START_S
        rate_of_command = _peak(np.abs(derivative(t, rate_command))[later])
        bound = None if rate_of_command is None else error_gain * rate_of_command
        x1 = series.body_rate_radps - s2        # CABFTSMC's s2 diagnostic is e2 = omega - x1
        measured = _peak(np.abs(rate_command - x1)[later])
        rows.append(Condition(
            law, 'Section 3.2, (1)-(2)', '|ω_c − x1| ≤ ‖g‖₁ sup |ω̇_c| (the filter\'s error set)',
            bound, measured, 'rad/s',
            None if bound is None or measured is None else measured <= bound,
            f'sup |ω̇_c| = {_g(rate_of_command)} rad/s² for t ≥ {FILTER_START_S:g} s, '
            f'‖g‖₁ = {error_gain:.4g} s (ω_f {gains["rate_filter_natural_frequency_radps"]:g} '
            f'rad/s, ζ {gains["rate_filter_damping"]:g}); "available" is the recorded error'))

    # Remark 10: Levant's constant L bounds |e1''|.
    e1 = series.attitude_rad - series.command_rad
    accel = np.abs(derivative(t, derivative(t, e1)))
    required = _peak(accel)
    lipschitz = gains['attitude_differentiator_lipschitz']
    rows.append(Condition(
        law, 'Remark 10', "L ≥ sup |ë1| (the e1 differentiator's premise)", required,
        lipschitz, 'rad/s²', None if required is None else lipschitz >= required,
        f'after {TRANSIENT_S:g} s: {_g(_peak(accel[t >= TRANSIENT_S]))} rad/s²'))

    # Sections 3.1-3.2: the fast terminal exponents.
    exponents = [(gains['q1'], gains['p1']), (gains['q2'], gains['p2'])]
    rows.append(Condition(
        law, 'Sections 3.1, 3.2', 'q/p: positive odd integers, q < p',
        None, None, '-', all(odd_ratio(q, p) for q, p in exponents),
        ', '.join(f'{q}/{p}' for q, p in exponents)))
    return rows


def conditions_table(rows: list[Condition]) -> list[str]:
    """Markdown, one row per condition of one run."""
    def number(value) -> str:
        return '—' if value is None else f'{value:.3g}'

    def escaped(text: str) -> str:
        return text.replace('|', '\\|')
    lines = ['| assumption | what must hold | required by the scenario | the law brings | '
             'unit | holds | how |', '|---|---|---:|---:|---|---|---|']
    for row in rows:
        verdict = {True: 'yes', False: '**no**', None: '—'}[row.holds]
        lines.append(f'| {row.assumption} | {escaped(row.requirement)} | '
                     f'{number(row.required)} | {number(row.available)} | {row.unit} | '
                     f'{verdict} | {escaped(row.note)} |')
    return lines
