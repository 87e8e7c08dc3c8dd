"""The soak's checks on synthetic series, so each can fail (tests/graph/test_soak.py flies a
short real soak)."""

from __future__ import annotations

import pytest
from rlv_experiments.soak import evaluate, fitted_change, linear_fit, step_times_ms

PERIOD_S = 0.01
COUNTS = {'/clock': (1000, 1000), '/rlv/torque_command': (1000, 1000)}


def synthetic(minutes=10, rss=lambda t: 50_000, step_ms=lambda t: 0.5,
              size=lambda t: 20_000 * t, lag=lambda t: 50, cpu_ms=None):
    """One sample per simulated second, as the plant's progress reports give them;
    ``cpu_ms(t)``: the CPU one step costs the graph (default: 1.5 x the wall time)."""
    cpu_ms = cpu_ms or (lambda t: 1.5 * step_ms(t))
    samples, wall, cpu = [], 0.0, 0.0
    for t in range(minutes * 60 + 1):
        if t:
            wall += step_ms(t) * 1e-3 / PERIOD_S
            cpu += cpu_ms(t) * 1e-3 / PERIOD_S
        samples.append({'sim_s': float(t), 'stepping_wall_s': wall,
                        'recorder_lag_steps': lag(t), 'mcap_bytes': size(t),
                        'rss_kib': {role: rss(t) for role in ('plant', 'recorder')},
                        'cpu_s': {'plant': 0.6 * cpu, 'recorder': 0.4 * cpu},
                        'probe_ms': 0.8})
    return samples


def judge(samples, counts=COUNTS, peers_lost=0):
    return evaluate(samples, counts, PERIOD_S, 100, peers_lost)['targets']


def test_a_flat_lossless_soak_meets_every_target():
    targets = judge(synthetic())
    assert targets == {'rss_growth_lt_5pct': True, 'step_time_flat': True, 'zero_loss': True,
                       'mcap_size_linear': True}


def test_a_memory_leak_after_the_warm_up_fails_rss_but_warm_up_growth_does_not():
    assert not judge(synthetic(rss=lambda t: 50_000 + 10 * t))['rss_growth_lt_5pct']  # +11 %
    warm_up_only = synthetic(rss=lambda t: 30_000 + 300 * min(t, 60))
    assert judge(warm_up_only)['rss_growth_lt_5pct']


def test_a_growing_step_time_fails_flatness():
    assert not judge(synthetic(step_ms=lambda t: 0.5 + 0.0005 * t))['step_time_flat']


def test_flatness_is_the_work_per_step_not_the_neighbours_load():
    """Wall time that comes and goes with the machine's load, the same CPU per step: flat;
    the same wall time with growing CPU per step (a leak of work): not flat."""
    loaded = synthetic(step_ms=lambda t: 0.5 * (2.0 if 200 < t < 400 else 1.0),
                       cpu_ms=lambda t: 0.75)
    result = evaluate(loaded, COUNTS, PERIOD_S, 100, 0)
    assert result['targets']['step_time_flat']
    assert result['figures']['step_cpu_ms_mean'] == pytest.approx(0.75)
    assert abs(result['figures']['step_wall_change']) > 0.0
    assert not judge(synthetic(cpu_ms=lambda t: 0.75 + 0.001 * t))['step_time_flat']


def test_loss_a_lost_peer_or_a_queue_beyond_the_window_fail_zero_loss():
    assert not judge(synthetic(), counts={'/clock': (1000, 999)})['zero_loss']
    assert not judge(synthetic(), peers_lost=1)['zero_loss']
    assert not judge(synthetic(lag=lambda t: 101))['zero_loss']


def test_a_file_growing_faster_later_is_not_linear():
    quadratic = synthetic(size=lambda t: 20_000 * t + 20 * t * t)
    assert not judge(quadratic)['mcap_size_linear']


def test_the_fit_helpers():
    slope, intercept, r2 = linear_fit([0, 1, 2, 3], [1, 3, 5, 7])
    assert (slope, intercept, r2) == (pytest.approx(2.0), pytest.approx(1.0), pytest.approx(1.0))
    assert fitted_change([0.0, 10.0], [100.0, 110.0]) == pytest.approx(0.1)
    mid, ms = step_times_ms([0.0, 1.0, 1.0, 2.0], [0.0, 0.5, 0.5, 1.5], PERIOD_S)
    assert list(mid) == [0.5, 1.5] and list(ms) == [pytest.approx(5.0), pytest.approx(10.0)]
    with pytest.raises(ValueError, match='too few'):
        evaluate(synthetic()[:3], COUNTS, PERIOD_S, 100, 0)


