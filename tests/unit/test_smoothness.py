"""Steady-state smoothness (issue: smooth control in steady state; docs/design.md §7).

The metric on a synthetic signal of known amplitude, and the laws' steady-state
torque oscillation on the reference scenario (no ROS: rlv_sil.engines.direct.simulate).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rlv_analysis.metrics import (
    AXES,
    CHANNELS,
    MANEUVER_MARGIN_S,
    RunSeries,
    compute_metrics,
    steady_windows,
)
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_sil.engines.direct import simulate

SMOOTH_PERCENT = 1.0          # target: <= 1 % of the 3e5 N m limit
TRACKING_DEG = 0.5
PERIOD_S = 0.01


def synthetic(settled=True):
    """20 s at 100 Hz: a still command, a 10-14 s transition, still again. The torque
    carries a 0.3 Hz swing of 5e4 N m and a trend (content below 1 Hz), a 4.2 Hz
    oscillation of 3000 N m peak-to-peak on roll, 6 Hz of 600 N m on pitch, nothing fast on
    yaw, and a large spike inside the maneuver window (to be left out)."""
    t = np.arange(0.0, 20.0, PERIOD_S)
    command = np.zeros((t.size, 3))
    ramp = np.clip((t - 10.0) / 4.0, 0.0, 1.0)
    command[:, 2] = math.radians(20.0) * (1.0 - 2.0 * ramp)
    attitude = command.copy()
    if not settled:
        attitude[:, 0] += math.radians(1.0)
    slow = 5e4 * np.sin(2 * np.pi * 0.3 * t) + 2e3 * t
    torque = np.stack([slow + 1500.0 * np.sin(2 * np.pi * 4.2 * t),
                       slow + 300.0 * np.sin(2 * np.pi * 6.0 * t), slow], axis=1)
    torque[(t > 11.0) & (t < 11.2)] += 1e5
    return RunSeries(t, attitude, command, torque, np.clip(torque, -3e5, 3e5),
                     np.zeros_like(torque))


def test_oscillation_metric_recovers_a_known_amplitude_and_frequency():
    metrics = compute_metrics(synthetic(), np.full(3, TORQUE_LIMIT_NM))
    windows = metrics['steady_oscillation']['windows_s']
    # settling 0 + 1 s to the transition's start, then from 14 s + the margin to the end.
    assert len(windows) == 2
    assert windows[0][0] == pytest.approx(1.0) and windows[0][1] == pytest.approx(10.0, abs=0.02)
    assert windows[1][0] == pytest.approx(14.0 + MANEUVER_MARGIN_S, abs=0.02)
    torque = metrics['torque']
    assert torque['roll']['steady_oscillation_pp_Nm'] == pytest.approx(3000.0, rel=0.05)
    assert torque['roll']['steady_oscillation_frequency_Hz'] == pytest.approx(4.2, abs=0.15)
    assert torque['roll']['steady_oscillation_percent_of_limit'] == pytest.approx(1.0, rel=0.05)
    assert torque['pitch']['steady_oscillation_pp_Nm'] == pytest.approx(600.0, rel=0.1)
    assert torque['pitch']['steady_oscillation_frequency_Hz'] == pytest.approx(6.0, abs=0.15)
    # Yaw: only the slow swing (2 % of its 1e5 N m peak-to-peak may leak through).
    assert torque['yaw']['steady_oscillation_pp_Nm'] < 0.02 * 1e5


def test_oscillation_metric_needs_a_settled_run_and_a_limit_for_the_share():
    unsettled = compute_metrics(synthetic(settled=False), np.full(3, TORQUE_LIMIT_NM))
    assert unsettled['steady_oscillation']['windows_s'] == []
    assert all(unsettled['torque'][a]['steady_oscillation_pp_Nm'] is None for a in AXES)
    unlimited = compute_metrics(synthetic(), None)
    assert unlimited['torque']['roll']['steady_oscillation_percent_of_limit'] is None
    assert (unlimited['torque']['roll']['steady_oscillation_pp_Nm']
            == pytest.approx(3000.0, rel=0.05))
    series = synthetic()
    # Settled at 8.5 s: less than OSCILLATION_MIN_WINDOW_S before the maneuver, no first window.
    assert len(steady_windows(series.time_s, series.command_rad, 8.5)) == 1


def case_metrics(law, period_s):
    """10 s of the law's case (CABFTSMC: Case 2 with the limit; ABFTSMC: Case 1)."""
    limit = TORQUE_LIMIT_NM if law == 'cabftsmc' else None
    params = {'torque_limit_Nm': TORQUE_LIMIT_NM} if limit else {}
    run = simulate(law, limit, period_s=period_s, duration_s=10.0, params=params)
    assert run['completed']
    series = RunSeries(run['t'], run['attitude'], run['command'], run['torque'], run['applied'],
                       run['rate'])
    return compute_metrics(series, np.full(3, TORQUE_LIMIT_NM)), run


def assert_smooth_and_tracking(metrics):
    shares = [metrics['torque'][a]['steady_oscillation_percent_of_limit'] for a in AXES]
    assert all(v is not None and v <= SMOOTH_PERCENT for v in shares), shares
    late = [metrics['channels'][c]['max_abs_error_after_8s_deg'] for c in CHANNELS]
    assert all(v < TRACKING_DEG for v in late), late


@pytest.mark.parametrize('law', ['cabftsmc', 'abftsmc'])
def test_case_torque_is_smooth_in_the_steady_state_at_100_hz(law):
    metrics, run = case_metrics(law, 0.01)
    assert_smooth_and_tracking(metrics)
    if law == 'cabftsmc':
        # The saturation-degree estimate rose in the saturated transient and came back.
        beta = run['diag']['adaptive_estimates'][:, 2]
        assert beta.max() > 1.0 + 1e-3 and beta[-1] < 1.0 + 1e-3


def test_the_papers_sign_switching_oscillates():
    """The finding (controller README): with sign(s1) in the integrated switching term
    of omega_n, Case 2's torque oscillates by several % of the limit."""
    run = simulate('cabftsmc', TORQUE_LIMIT_NM, duration_s=10.0,
                   params={'torque_limit_Nm': TORQUE_LIMIT_NM, 'switching_boundary_s1': 0.0})
    series = RunSeries(run['t'], run['attitude'], run['command'], run['torque'], run['applied'],
                       run['rate'])
    metrics = compute_metrics(series, np.full(3, TORQUE_LIMIT_NM))
    assert max(metrics['torque'][a]['steady_oscillation_percent_of_limit'] for a in AXES) > 5.0


@pytest.mark.slow
@pytest.mark.parametrize('law', ['cabftsmc', 'abftsmc'])
def test_case_torque_is_smooth_in_the_steady_state_at_1_khz(law):
    metrics, _ = case_metrics(law, 0.001)
    assert_smooth_and_tracking(metrics)
