"""Control laws (rlv_controller.laws): interface, filters, finite-time behaviour and
closed-loop targets on the reference scenario (docs/design.md sections 5-7). No ROS.

The closed loop is rlv_sil.engines.direct.simulate: the plant's pure model
(rlv_plant.plant_model.PlantModel) exactly as the plant node uses it.
"""

from __future__ import annotations

import functools
import math
import sys
from pathlib import Path

import numpy as np
import pytest

_SRC = Path(__file__).resolve().parents[2] / 'ros2_ws' / 'src'
for _package in ('rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller', 'rlv_experiments'):
    try:
        __import__(_package)
    except ImportError:
        sys.path.insert(0, str(_SRC / _package))

from law_relations import (  # noqa: E402
    fast_terminal_reaching_time,
    second_order_response,
    terminal_attractor,
)
from rotational import nominal_inertia_matrix  # noqa: E402

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM  # noqa: E402
from rlv_controller.laws import (  # noqa: E402
    DEFAULT_LAW,
    LAWS,
    REGISTRY,
    law_names,
    make_law,
    validate_params,
)
from rlv_controller.laws.base import REQUIRED_DIAGNOSTICS  # noqa: E402
from rlv_controller.laws.filters import LevantDifferentiator, SecondOrderFilter  # noqa: E402
from rlv_guidance.command_profile import transitions_profile  # noqa: E402
from rlv_sil.engines.direct import simulate  # noqa: E402

J0 = nominal_inertia_matrix()
U_MAX = TORQUE_LIMIT_NM
TRACKING_LIMIT_DEG = 0.5
REVERSAL_WINDOW_S = (10.0, 16.0)       # bank reversal 10-14 s plus the 2 s allowed after it


def _constant_profile(duration_s):
    return transitions_profile(duration_s, 0.01, (10.0, 0.0, 20.0), [])


@functools.lru_cache(maxsize=None)
def reference_run(law_name, limit_Nm=None, period_s=0.01, duration_s=20.0):
    return simulate(law_name, limit_Nm, period_s, duration_s)


def error_deg(run):
    return np.degrees(run['attitude'] - run['command'])


def settling_times_s(run, band_deg=0.2, before_s=10.0):
    """Last time each channel's error leaves the +-band before ``before_s`` (docs/design.md 7)."""
    error = np.abs(error_deg(run))
    result = []
    for axis in range(3):
        outside = np.where((run['t'] < before_s) & (error[:, axis] > band_deg))[0]
        result.append(run['t'][outside[-1]] + run['period_s'] if outside.size else 0.0)
    return np.array(result)


def max_error_after_deg(run, after_s=8.0, exclude=REVERSAL_WINDOW_S):
    t = run['t']
    mask = t > after_s
    if exclude is not None:
        mask &= ~((t >= exclude[0]) & (t <= exclude[1]))
    return np.abs(error_deg(run)[mask]).max(axis=0)


def total_variation_per_s(run):
    return np.abs(np.diff(run['applied'], axis=0)).sum(axis=0) / (run['t'][-1] - run['t'][0])


# ----------------------------------------------------------------- interface

def test_registry_lists_its_laws_and_rejects_unknown_names():
    names = law_names()
    assert names == tuple(REGISTRY) == tuple(LAWS) and DEFAULT_LAW in names
    for name in names:
        law_class = LAWS[name]
        assert law_class.NAME == name and set(law_class.PARAMETERS)
    with pytest.raises(ValueError) as info:
        make_law('pid', {}, J0, 0.01)
    message = str(info.value)
    assert "'pid'" in message and all(name in message for name in names)


@pytest.mark.parametrize('name', sorted(LAWS))
def test_parameter_specs_are_complete_and_defaults_valid(name):
    law_class = LAWS[name]
    assert law_class.PARAMETERS
    for pname, spec in law_class.PARAMETERS.items():
        assert spec.name == pname and spec.type in ('double', 'integer', 'bool',
                                                    'double_array'), pname
        assert spec.description, pname
        if spec.type != 'bool':
            values = np.atleast_1d(np.asarray(spec.default, dtype=float))
            assert values.size == (3 if spec.type == 'double_array' else 1), pname
            assert spec.type != 'double_array' or (spec.length == 3 and spec.broadcast), pname
            assert np.all(values >= spec.minimum) and np.all(values <= spec.maximum), pname
    validated = validate_params(law_class, {})
    assert set(validated) == set(law_class.PARAMETERS)


@pytest.mark.parametrize('name', sorted(LAWS))
def test_validate_params_rejects_out_of_range_with_name_and_range(name):
    law_class = LAWS[name]
    pname, spec = next((n, s) for n, s in law_class.PARAMETERS.items() if s.type == 'double_array')
    bad = [spec.maximum * 10.0 + 1.0] * 3
    with pytest.raises(ValueError) as info:
        validate_params(law_class, {pname: bad})
    assert repr(pname) in str(info.value) and str(spec.maximum) in str(info.value)
    with pytest.raises(ValueError, match=pname):
        validate_params(law_class, {pname: [1.0, 2.0]})          # wrong length
    with pytest.raises(ValueError, match='no_such_gain'):
        validate_params(law_class, {'no_such_gain': 1.0})
    with pytest.raises(ValueError):
        make_law(name, {pname: bad}, J0, 0.01)


def test_validate_params_rejects_negative_scalar_and_even_exponents():
    with pytest.raises(ValueError) as info:
        validate_params(LAWS['cabftsmc'], {'torque_limit_Nm': -1.0})
    assert "'torque_limit_Nm'" in str(info.value) and '[1.0, 1000000000.0]' in str(info.value)
    with pytest.raises(ValueError, match='q1'):
        validate_params(LAWS['abftsmc'], {'q1': 4})
    with pytest.raises(ValueError, match='q2'):
        validate_params(LAWS['cabftsmc'], {'q2': 9, 'p2': 7})


@pytest.mark.parametrize('name', sorted(LAWS))
def test_step_outputs_torque_and_required_diagnostics(name):
    law = make_law(name, {}, J0, 0.01)
    output = law.step(np.radians([2.0, 1.0, 5.0]), np.zeros(3), np.radians([10.0, 0.0, 20.0]))
    assert output.torque_Nm.shape == (3,) and np.all(np.isfinite(output.torque_Nm))
    for key in REQUIRED_DIAGNOSTICS:
        assert output.diagnostics[key].shape == (3,), key
        assert np.all(np.isfinite(output.diagnostics[key])), key


# ------------------------------------------------------------- finite time

@pytest.mark.parametrize('channel', [0, 1, 2])
def test_fast_terminal_manifold_reaches_zero_before_computed_time(channel):
    """On s1 = 0 the error obeys e' = -l1 e - l2 sig(e)^(q/p): zero in finite time T."""
    p = validate_params(LAWS['abftsmc'], {})
    l1, l2 = p['lambda11'][channel], p['lambda12'][channel]
    q, pp = p['q1'], p['p1']
    e0 = math.radians([-8.0, 1.0, -15.0][channel])
    bound = fast_terminal_reaching_time(e0, l1, l2, q, pp)
    assert 0.5 < bound < 10.0

    def integrate(terminal_gain, until_s, h=1e-4):
        e, t = np.array([e0]), 0.0
        def f(x):
            return terminal_attractor(x, np.array([l1]), np.array([terminal_gain]), q / pp)
        while t < until_s:
            k1 = f(e)
            k2 = f(e + 0.5 * h * k1)
            k3 = f(e + 0.5 * h * k2)
            k4 = f(e + h * k3)
            e = e + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
            if abs(e[0]) < 1e-6:
                return t
        return None

    reached = integrate(l2, 1.01 * bound)
    assert reached is not None and reached <= 1.01 * bound
    # The linear manifold alone (no terminal term) is only exponential: it cannot.
    assert integrate(0.0, 1.01 * bound) is None


@pytest.mark.parametrize('layers', ['sign', 'shipped'])
def test_closed_loop_error_vanishes_on_nominal_model_before_bound(layers):
    """Nominal plant (J = J0, no disturbance), constant command, 1 ms control:
    once |s1| is small the attitude error must follow the terminal manifold and
    fall below 1e-6 rad within the manifold's finite time from that state
    (plus 0.5 s for the reaching phase of s1 and the filters). The exact bound is
    the paper's law (sign() switching, layers 0); with the shipped boundary layers
    the convergence is practical: s1 is only driven to zero at the finite gain
    (k1 + rho1)/phi1 inside the layer, and the error stays below 1e-4 rad after the
    bound (1e-6 rad is reached ~0.2 s later, controller README)."""
    exact = layers == 'sign'
    params = {'switching_boundary_s1': 0.0, 'switching_boundary_s2': 0.0} if exact else {}
    run = simulate('abftsmc', period_s=0.001, duration_s=6.0, nominal=True,
                   profile=_constant_profile(6.0), params=params)
    p = validate_params(LAWS['abftsmc'], {})
    t = run['t']
    error = np.abs(run['attitude'] - run['command'])
    s1 = np.abs(run['diag']['s1'])
    for axis in range(3):
        # First time the sliding variable is within 1 % of its initial size.
        start = np.argmax(s1[:, axis] < 0.01 * max(s1[0, axis], 1e-9))
        assert start > 0
        bound = t[start] + fast_terminal_reaching_time(
            error[start, axis], p['lambda11'][axis], p['lambda12'][axis], p['q1'], p['p1'])
        below = np.where(error[:, axis] < 1e-6)[0]
        assert below.size and (t[below[0]] <= bound + 0.5 or not exact), (axis, bound)
        # Afterwards the sampled sign switching leaves a residual limit cycle of
        # about 1e-5 rad (measured): bounded well below 1e-4 rad (0.006 deg).
        assert np.all(error[t > bound + 0.5, axis] < 1e-4)


# ---------------------------------------------------------------- adaptation

def test_adaptive_estimates_stay_bounded_with_dead_zone():
    profile = _constant_profile(8.0)
    with_zone = simulate('abftsmc', duration_s=8.0, profile=profile, translational=False)
    without = simulate('abftsmc', duration_s=8.0, profile=profile, translational=False,
                       params={'delta1': 0.0, 'delta2': 0.0})
    t = with_zone['t']
    late = (t > 4.0)
    growth_with = np.ptp(with_zone['diag']['adaptive_estimates'][late, :2], axis=0)
    growth_without = np.ptp(without['diag']['adaptive_estimates'][late, :2], axis=0)
    # rho1_hat, rho2_hat stop once |s| is in the dead zone; without it they keep rising.
    assert np.all(growth_with <= 0.2 * growth_without)
    assert growth_without[1] > 0.0
    cab = reference_run('cabftsmc', U_MAX)
    estimates = cab['diag']['adaptive_estimates']
    assert np.all(np.isfinite(estimates))
    assert np.all(estimates[:, 2] >= 1.0) and np.all(estimates[:, 2] <= 2.0)   # 1/theta bound
    late = cab['t'] > 16.0
    assert np.all(np.ptp(estimates[late], axis=0) < 0.01 * (1.0 + np.abs(estimates[-1])))


# ----------------------------------------------------------------- filters

def test_command_filter_tracks_sinusoid_with_second_order_gain_and_phase():
    period, wf, zeta, w = 1e-3, 20.0, 0.7, 8.0
    flt = SecondOrderFilter(wf, zeta, period, size=1)
    flt.reset([0.0])
    t = np.arange(0.0, 6.0, period)
    x1 = np.array([flt.update([math.sin(w * tk)])[0][0] for tk in t])
    # The held sample over [t_k, t_k + T] and x1 read at t_k + T: delay T/2.
    t_out = t + period
    fit = t_out > 3.0
    basis = np.column_stack((np.sin(w * t_out[fit]), np.cos(w * t_out[fit])))
    (a, b), *_ = np.linalg.lstsq(basis, x1[fit], rcond=None)
    gain, phase = math.hypot(a, b), math.atan2(b, a)
    expected = second_order_response(wf, zeta, w) * np.exp(-1j * w * period / 2.0)
    assert abs(gain - abs(expected)) < 0.005 * abs(expected)
    assert abs(phase - np.angle(expected)) < 0.005
    assert phase < -0.5          # a real lag (about -0.66 rad here), not a pass-through


def test_command_filter_period_mean_rate_is_unbiased_on_a_staircase_ramp():
    flt = SecondOrderFilter(150.0, 0.8, 0.01, size=1)
    flt.reset([0.0])
    for k in range(300):
        flt.update([0.01 * k])           # slope 1 /s, sampled every 10 ms
    assert abs(flt.x2_mean[0] - 1.0) < 1e-6
    assert flt.x2[0] < 0.9               # the end-of-period value is biased by the ripple


def test_differentiator_recovers_derivative_of_noisy_sine():
    rng = np.random.default_rng(7)        # fixed seed: deterministic test data
    period = 1e-3
    t = np.arange(0.0, 5.0, period)
    signal = np.sin(2.0 * t) + 1e-4 * rng.standard_normal(t.size)
    diff = LevantDifferentiator(lipschitz=8.0, boundary_width=1e-3, period_s=period, size=1)
    diff.reset([0.0], [2.0])
    estimate = np.array([diff.update([value])[0] for value in signal])
    truth = 2.0 * np.cos(2.0 * t)
    late = t > 1.0
    error = np.abs(estimate - truth)[late].max()
    finite_difference = np.abs(np.diff(signal) / period - truth[1:])[late[1:]].max()
    assert error < 0.1                    # 5 % of the derivative's amplitude
    assert error < 0.25 * finite_difference


# -------------------------------------------------------- closed loop targets

@pytest.mark.parametrize('name,limit', [('abftsmc', None), ('bosmc', None), ('cabftsmc', U_MAX)])
def test_tracks_reference_scenario(name, limit):
    run = reference_run(name, limit)
    assert run['completed']
    assert np.all(max_error_after_deg(run) < TRACKING_LIMIT_DEG)
    # Also inside the bank-reversal window.
    assert np.all(max_error_after_deg(run, exclude=None) < TRACKING_LIMIT_DEG)


def test_abftsmc_unconstrained_settles_fast_and_exceeds_the_limit():
    run = reference_run('abftsmc')
    settle = settling_times_s(run)
    assert np.all(settle < 3.5) and np.all(settle > 0.5)
    assert np.max(np.abs(run['torque'])) > U_MAX
    late = run['t'] > 3.0
    assert np.max(np.abs(run['torque'][late])) < U_MAX


def test_cabftsmc_saturates_only_in_transient_and_settles_later_than_abftsmc():
    cab = reference_run('cabftsmc', U_MAX)
    saturated = np.any(np.abs(cab['torque']) > U_MAX, axis=1)
    assert saturated.any()
    assert cab['t'][saturated].max() < 3.0
    assert np.all(cab['diag']['saturation_degree'][cab['t'] > 3.0] == 1.0)
    assert np.min(cab['diag']['saturation_degree']) < 1.0
    slower = settling_times_s(cab) - settling_times_s(reference_run('abftsmc'))
    assert slower[0] > 0.0 and slower[2] > 0.0      # alpha and sigma respond slower


def test_abftsmc_with_plant_clipping_fails_to_track():
    run = reference_run('abftsmc', U_MAX, duration_s=12.0)
    failed = (not run['completed']) or np.max(np.abs(error_deg(run)[run['t'] > 8.0])) > 5.0
    assert failed


def test_bosmc_chatters_ten_times_more_than_abftsmc():
    ratio = total_variation_per_s(reference_run('bosmc')) / total_variation_per_s(
        reference_run('abftsmc'))
    assert np.all(ratio >= 10.0), ratio


def test_cabftsmc_tracks_at_1ms_control_period():
    run = simulate('cabftsmc', U_MAX, period_s=0.001, duration_s=10.0,
                   profile=_constant_profile(10.0))
    assert run['completed']
    assert np.all(max_error_after_deg(run, 5.0, exclude=None) < 0.05)
    assert np.all(settling_times_s(run) < 3.5)


@pytest.mark.parametrize('name', sorted(LAWS))
def test_deterministic_and_reset_restores_initial_behaviour(name):
    first = simulate(name, U_MAX, duration_s=1.5)
    second = simulate(name, U_MAX, duration_s=1.5)
    assert np.array_equal(first['torque'], second['torque'])
    law = make_law(name, {}, J0, 0.01)
    inputs = [(np.radians([2.0 + k, 1.0, 5.0]), np.full(3, 0.01 * k),
               np.radians([10.0, 0.0, 20.0])) for k in range(20)]
    once = [law.step(*args).torque_Nm for args in inputs]
    law.reset()
    again = [law.step(*args).torque_Nm for args in inputs]
    assert np.array_equal(np.array(once), np.array(again))
