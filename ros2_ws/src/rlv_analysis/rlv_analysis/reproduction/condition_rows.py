"""The seed's stability conditions on one recorded run (``law_conditions``), no ROS.

Every condition on the run's signals is judged in time (``conditions.judged_in_time``):
the requirement and what the law brings at the same instant, the share of the run where
it holds. The pure pieces are in ``conditions``; this module reads the run's settings and
recording and builds the rows, each labelled with what it computes.
"""

from __future__ import annotations

import math

import numpy as np

from rlv_analysis.reproduction.conditions import (
    FILTER_START_S,
    TRANSIENT_S,
    Condition,
    attitude_kinematics,
    derivative,
    filter_error_gain,
    judged_in_time,
    lumped_bound,
    lumped_uncertainty,
    model_simplification,
    odd_ratio,
    peak,
    reference_disturbance_bound,
    shown,
    switching_gain,
)


def true_inertia(plant: dict) -> np.ndarray:
    from rlv_plant.injections import true_inertia as truth
    return truth(np.array(plant['nominal_inertia_kgm2']).reshape(3, 3),
                 plant['inertia_error_scale'],
                 np.array(plant['inertia_error_matrix_kgm2']).reshape(3, 3),
                 plant['inertia_perturbation'])


def plant_attitude_rate(record) -> np.ndarray | None:
    """[alpha', beta', sigma'] per sample from the plant's own equations at the recorded
    states (geodetic fix, flight path, attitude, body rates); None where the recording
    lacks the trajectory. The attitude rows of the derivative need no torque."""
    from rlv_analysis.run_data import read_stamped
    from rlv_common import contract
    from rlv_plant.plant_parameters import build_plant_model
    from rlv_plant.six_dof import EARTH_RADIUS_M
    series = record.series
    stamped, messages = read_stamped(record.run_dir, [contract.FLIGHT_PATH], False,
                                     [contract.GEODETIC])
    path = stamped[contract.FLIGHT_PATH.name]
    fixes = {fix.header.stamp.sec * 1_000_000_000 + fix.header.stamp.nanosec: fix
             for fix in messages[contract.GEODETIC.name]}
    if not path or not fixes:
        return None
    dynamics = build_plant_model(dict(record.settings.nodes['plant'])).dynamics
    rates = np.full((series.time_s.size, 3), np.nan)
    zero = np.zeros(3)
    for k, stamp in enumerate(np.round(series.time_s * 1e9).astype(np.int64)):
        fix, flight = fixes.get(int(stamp)), path.get(int(stamp))
        if fix is None or flight is None:
            continue
        state = np.array([EARTH_RADIUS_M + fix.altitude, math.radians(fix.longitude),
                          math.radians(fix.latitude), *flight, *series.attitude_rad[k],
                          *series.body_rate_radps[k]])
        rates[k] = dynamics.derivative(state, zero)[6:9]
    return rates


def disturbance_rows(law, plant, t, disturbance) -> tuple[list[Condition], float | None]:
    """Assumption 1, and the bound d_sup it gives."""
    if plant['disturbance_model'] == 'reference_sinusoid':
        d_sup, d_rate_sup = reference_disturbance_bound(plant['disturbance_amplitude_Nm'])
        note = 'd̄ = 3A bounds A (1 + sin(πt/125 + φ) + sin(πt/250 + φ)) for every t'
    else:
        d_sup = peak(np.abs(disturbance)) if disturbance is not None else None
        d_rate_sup = (peak(np.abs(derivative(t, disturbance))) if disturbance is not None
                      else None)
        note = f'{plant["disturbance_model"]}: the recorded maximum'
    return [Condition(law, 'Assumption 1', '|d_i| ≤ d̄, |ḋ_i| bounded, both known',
                      d_sup, None, 'N m', d_sup is not None and math.isfinite(d_sup),
                      note + (f'; |ḋ_i| ≤ {d_rate_sup:.3g} N m/s' if d_rate_sup else ''))], d_sup


def outer_rows(record, law, gains, estimates) -> list[Condition]:
    """Assumptions 2-3 (the model-simplification term the outer switching gain must
    dominate) and the premise omega = omega_c their derivation rests on."""
    series, t = record.series, record.series.time_s
    rows = []
    rho1_t = estimates[:, 0] if estimates is not None else np.full(t.size, np.nan)
    brings = switching_gain(gains['k1'], rho1_t)
    attitude_rate = plant_attitude_rate(record)
    if attitude_rate is not None:
        delta_omega = model_simplification(attitude_rate, series.attitude_rad,
                                           series.body_rate_radps)
        size = np.abs(delta_omega).max(axis=1)
        rows.append(Condition(
            law, 'Assumption 2', '|ΔΩ_i| ≤ an unknown constant (ΔΩ = Ω̇ − R ω, the model '
            'simplification)', peak(size), None, 'rad/s', bool(np.isfinite(size).any()),
            'ΔΩ from the plant\'s equations at the recorded states (the velocity frame\'s '
            f'turn: lift, gravity, the Earth); after {TRANSIENT_S:g} s: '
            f'{shown(peak(size[t >= TRANSIENT_S]))} rad/s'))
        rows.append(judged_in_time(
            law, 'Assumption 3', 'k1 + ρ̂1 ≥ ρ1 ≥ |d/dt ΔΩ_i| (ω = ω_c reached)', t,
            np.abs(derivative(t, delta_omega)).max(axis=1), brings, 'rad/s²',
            f'k1 = {min(gains["k1"]):g}, ρ̂1 peak {shown(peak(rho1_t))}'))
    rate_command = record.extras.get('rate_command')
    if rate_command is not None:
        leftover = attitude_kinematics(series.attitude_rad,
                                       series.body_rate_radps - rate_command)
        rows.append(judged_in_time(
            law, 'Eq. (16) premise', 'k1 + ρ̂1 ≥ |d/dt R (ω − ω_c)|: what the premise '
            'ω = ω_c leaves to the outer switching term', t,
            np.abs(derivative(t, leftover)).max(axis=1), brings, 'rad/s²',
            'not an assumption of the seed: the rate loop\'s error reaching s1 while ω ≠ ω_c'))
    return rows


def inner_rows(record, law, gains, plant, estimates, d_sup) -> list[Condition]:
    """Assumption 8 and 7 (CABFTSMC) or 5 (ABFTSMC): the inner loop's uncertainty."""
    series, extras, t = record.series, record.extras, record.series.time_s
    J0 = np.array(gains['nominal_inertia_kgm2']).reshape(3, 3)
    disturbance = extras.get('disturbance')
    if disturbance is None:
        return []
    delta = lumped_uncertainty(J0, true_inertia(plant), series.applied_torque_Nm, disturbance,
                               series.body_rate_radps)
    scale = plant['inertia_error_scale']
    estimate = (lambda i: estimates[:, i]) if estimates is not None else (
        lambda i: np.full(t.size, np.nan))
    if law != 'cabftsmc':
        rate = np.abs(derivative(t, delta)).max(axis=1)
        return [judged_in_time(
            law, 'Assumption 5', 'k2 + ρ̂2 ≥ ρ2 ≥ |Δ̇_i| (u_n integrates the switching term)',
            t, rate, switching_gain(gains['k2'], estimate(1)), 'rad/s³',
            f'the seed adds J⁻¹ and J0⁻¹ terms; the error is multiplicative: with J = (1 '
            f'{scale:+g}) J0, Δ = J0⁻¹ (d − {scale:g} u) / (1 {scale:+g}), so Δ̇ carries the '
            'law\'s own torque rate and ρ2 bounds a signal the law makes; after '
            f'{TRANSIENT_S:g} s: {shown(peak(rate[t >= TRANSIENT_S]))} rad/s³; k2 = '
            f'{min(gains["k2"]):g}, ρ̂2 peak {shown(peak(estimate(1)))}')]
    limit = gains.get('torque_limit_Nm')
    bound = float(lumped_bound(J0, scale, d_sup, limit).max()) if d_sup else None
    rows = [judged_in_time(
        law, 'Assumption 8', 'k3 + ρ̂3 ≥ ρ3 ≥ |Δ_i| (the lumped uncertainty of ė2)', t,
        np.abs(delta).max(axis=1), switching_gain(gains['k3'], estimate(1)), 'rad/s²',
        f'Δ from the true inertia (J = J0 (1 {scale:+g})), the applied torque and d; worst '
        f'case with |u_i| ≤ {limit:.3g} N m: {shown(bound)} rad/s²; k3 = '
        f'{min(gains["k3"]):g}, ρ̂3 peak {shown(peak(estimate(1)))}')]
    theta = extras.get('saturation_degree')
    if theta is not None:
        rows.append(judged_in_time(
            law, 'Assumption 7', 'β̂ ϑ_i ≥ 1 (β̂ reaches 1/ϑ_min, ϑ_i = min(1, u_max/|u_i|))',
            t, np.ones(t.size), estimate(2) * np.min(theta, axis=1), '-',
            'a finding about the paper: adaptation cannot meet it - while axis i saturates '
            'ϑ_i = u_max/|u_i| and u ≈ β̂ J0 v, so β̂ ϑ_i ≈ u_max/|(J0 v)_i| does not depend '
            'on β̂ (raising β̂ raises |u_i| as much); it holds only while nothing saturates; '
            f'β̂ peak {shown(peak(estimate(2)))}, ϑ_min {shown(np.nanmin(theta))}'))
    return rows


def filter_row(record, law, gains) -> list[Condition]:
    """Section 3.2 (1)-(2): the filter's error within ||g||_1 sup |omega_c'| so far."""
    series, extras, t = record.series, record.extras, record.series.time_s
    rate_command, s2 = extras.get('rate_command'), extras.get('s2')
    if rate_command is None or s2 is None or law != 'cabftsmc':
        return []
    requirement = '|ω_c − x1| ≤ ‖g‖₁ sup_τ≤t |ω̇_c(τ)| (the filter\'s error set)'
    if not gains.get('rate_error_from_filter', True):
        return [Condition(law, 'Section 3.2, (1)-(2)', requirement, None, None, 'rad/s', None,
                          'not computable from the recording: with the seed\'s e2 = ω − ω_c '
                          'the s2 diagnostic no longer gives x1')]
    error_gain = filter_error_gain(gains['rate_filter_natural_frequency_radps'],
                                   gains['rate_filter_damping'])
    later = t >= FILTER_START_S
    command_rate = np.abs(derivative(t, rate_command)).max(axis=1)
    command_rate = np.where(later & np.isfinite(command_rate), command_rate, 0.0)
    x1 = series.body_rate_radps - s2        # CABFTSMC's s2 diagnostic is e2 = omega - x1
    error = np.abs(rate_command - x1).max(axis=1)
    return [judged_in_time(
        law, 'Section 3.2, (1)-(2)', requirement, t[later], error[later],
        error_gain * np.maximum.accumulate(command_rate)[later], 'rad/s',
        f'‖g‖₁ = {error_gain:.4g} s (ω_f {gains["rate_filter_natural_frequency_radps"]:g} '
        f'rad/s, ζ {gains["rate_filter_damping"]:g}), from t = {FILTER_START_S:g} s; '
        '"required" is the recorded error, "brings" the set\'s bound')]


def law_conditions(run) -> list[Condition]:
    """Every condition of the run's law (ABFTSMC or CABFTSMC) for the scenario it flew."""
    record = run.record
    nodes = record.settings.nodes
    plant, gains = nodes['plant'], nodes['controller']
    law = gains['controller']
    t = record.series.time_s
    estimates = record.extras.get('adaptive_estimates')
    rows, d_sup = disturbance_rows(law, plant, t, record.extras.get('disturbance'))
    rows += inner_rows(record, law, gains, plant, estimates, d_sup)
    rows += outer_rows(record, law, gains, estimates)
    rows += filter_row(record, law, gains)
    e1 = record.series.attitude_rad - record.series.command_rad
    accel = np.abs(derivative(t, derivative(t, e1))).max(axis=1)
    lipschitz = gains['attitude_differentiator_lipschitz']
    rows.append(judged_in_time(
        law, 'Remark 10', "L ≥ |ë1(t)| (the e1 differentiator's premise)", t, accel,
        np.full(t.size, lipschitz), 'rad/s²',
        f'after {TRANSIENT_S:g} s: {shown(peak(accel[t >= TRANSIENT_S]))} rad/s²'))
    exponents = [(gains['q1'], gains['p1']), (gains['q2'], gains['p2'])]
    rows.append(Condition(
        law, 'Sections 3.1, 3.2', 'q/p: positive odd integers, q < p',
        None, None, '-', all(odd_ratio(q, p) for q, p in exponents),
        ', '.join(f'{q}/{p}' for q, p in exponents)))
    return rows
