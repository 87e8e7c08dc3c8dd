"""Broken-loop estimation and margins (rlv_analysis.margins), against loops known in closed
form (issue 34; no ROS)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from margin_loops import PERIOD_S, analytic_margins, pd_loop, pd_scenario

from rlv_analysis import margins
from rlv_common import contract
from rlv_plant.non_ideal.excitation import multisine_harmonics, multisine_period
from rlv_sil import engines
from rlv_sil import scenario as scenarios
from rlv_sil.engines import direct

PERIOD_NS = 10_000_000


def fly_response(scenario, run_dir=None):
    """The run's response: from its MCAP when ``run_dir`` is given, else from memory."""
    if run_dir is not None:
        outcome = engines.fly_scenario(scenario, str(run_dir), engine=engines.DIRECT,
                                       report=False)
        assert outcome.failure is None, outcome.failure
        return margins.recorded_response(str(run_dir))
    code, failure, recording = direct.fly(scenarios.resolve_run(scenario, '',
                                                                scenarios.GRAPH_ROLES))
    assert code == 0, failure
    return margins.run_response(recording.stamped, PERIOD_NS)


@pytest.fixture(scope='module')
def pd_runs(tmp_path_factory, module_pd_law):
    """Three runs (one axis excited in each) with one step of actuator delay, the roll run
    from its MCAP; and the roll run without the delay."""
    pd_law = module_pd_law
    delayed = [fly_response(pd_scenario(pd_law, axis, delay_steps=1),
                            tmp_path_factory.mktemp('roll') if axis == 0 else None)
               for axis in range(3)]
    undelayed = fly_response(pd_scenario(pd_law, 0))
    return delayed, undelayed


def test_a_linear_loop_repeats_exactly_so_every_line_is_coherent(pd_runs):
    delayed, _ = pd_runs
    for axis, run in enumerate(delayed):
        assert run.excited_axes == (axis,)
        assert run.period_s == pytest.approx(2.0) and run.periods_used == 3
        assert run.window_s == pytest.approx((2.0, 10.0))
        assert np.all(run.coherence[axis] > 0.999)
        np.testing.assert_allclose(run.plant_input, run.command + run.excitation, rtol=1e-12)
    harmonics = multisine_harmonics(0.5, 40.0, 2.0, 40)
    np.testing.assert_allclose(delayed[0].frequency_hz, np.array(harmonics) / 2.0)


@pytest.mark.parametrize('delay_steps', [0, 1])
def test_the_measured_pd_margins_are_the_analytic_discrete_loops(pd_runs, delay_steps):
    delayed, undelayed = pd_runs
    run = delayed[0] if delay_steps else undelayed
    measured = margins.axis_margins(run, 0, PERIOD_S)
    truth = analytic_margins(pd_loop(delay_steps), 0.5, 40.0)
    assert measured.lines_left_out == 0
    assert measured.phase_margin_deg == pytest.approx(truth['phase_margin_deg'], abs=2.0)
    assert measured.gain_crossover_hz == pytest.approx(truth['gain_crossover_hz'], rel=0.02)
    assert measured.delay_margin_s == pytest.approx(truth['delay_margin_s'], rel=0.05)
    assert measured.delay_margin_steps == pytest.approx(truth['delay_margin_s'] / PERIOD_S,
                                                        rel=0.05)
    if truth['upper_gain_margin_db'] is None:     # no delay: -180 deg only at Nyquist
        assert measured.upper_gain_margin_db is None
    else:
        assert measured.upper_gain_margin_db == pytest.approx(truth['upper_gain_margin_db'],
                                                              abs=0.5)
        assert measured.upper_gain_crossover_hz == pytest.approx(
            truth['upper_gain_crossover_hz'], rel=0.02)
    assert measured.lower_gain_margin_db is None
    # the disk margin at the same lines: python-control's disk_margins on the analytic loop
    alpha, gain_db, phase_deg = control.disk_margins(pd_loop(delay_steps),
                                                     2 * math.pi * run.frequency_hz)
    assert measured.disk_margin == pytest.approx(alpha, rel=0.01)
    assert measured.disk_gain_margin_db == pytest.approx(gain_db, abs=0.5)
    assert measured.disk_phase_margin_deg == pytest.approx(phase_deg, abs=2.0)


def test_one_step_of_actuator_delay_lowers_the_delay_margin_by_one_period(pd_runs):
    delayed, undelayed = pd_runs
    lowered = (margins.axis_margins(undelayed, 0, PERIOD_S).delay_margin_s
               - margins.axis_margins(delayed[0], 0, PERIOD_S).delay_margin_s)
    assert lowered == pytest.approx(PERIOD_S, rel=0.05)


def test_the_3x3_response_is_the_scalar_loop_on_every_axis(pd_runs):
    delayed, _ = pd_runs
    matrices = margins.loop_matrix(delayed)
    z = np.exp(2j * math.pi * matrices['frequency_hz'] * PERIOD_S)
    scalar = pd_loop(1)(z)
    expected = scalar[:, None, None] * np.eye(3)
    scale = np.abs(scalar)[:, None, None]
    assert np.max(np.abs(matrices['L'] - expected) / scale) < 0.01
    np.testing.assert_allclose(matrices['S'] + matrices['T'], np.broadcast_to(
        np.eye(3), matrices['S'].shape), atol=1e-9)
    sensitivity = 1.0 / (1.0 + scalar)
    assert np.max(np.abs(matrices['S'][:, 0, 0] - sensitivity) / np.abs(sensitivity)) < 0.01
    alpha, _, _ = control.disk_margins(pd_loop(1), 2 * math.pi * matrices['frequency_hz'])
    assert margins.multiloop_disk_margin(matrices)['disk_margin'] == pytest.approx(alpha,
                                                                                  rel=0.01)


def synthetic_response(loop_of_s, noise_Nm: float = 0.0, seed: int = 0):
    """A run's stamped series for a continuous loop L(s) evaluated on the lines: c = -L u,
    u = d / (1 + L), with white noise on c (4 periods of 5 s, the default grid)."""
    samples, periods = 500, 4
    harmonics = multisine_harmonics(0.2, 40.0, 5.0, 60)
    d_period = np.array(multisine_period(harmonics, samples)) * 1.0e3
    d = np.tile(d_period, periods)
    spectrum = np.fft.rfft(d_period)
    response = np.zeros_like(spectrum)
    lines = np.array(harmonics)
    loop = loop_of_s(2j * math.pi * lines / 5.0)
    response[lines] = -loop / (1.0 + loop) * spectrum[lines]
    c = np.tile(np.fft.irfft(response, samples), periods)
    c += np.random.default_rng(seed).normal(0.0, noise_Nm, c.size)
    stamps = [(100 + n) * PERIOD_NS for n in range(d.size)]
    zeros = np.zeros(d.size)
    return {contract.EXCITATION_TORQUE.name: dict(zip(stamps, zip(d, zeros, zeros))),
            contract.TORQUE_COMMAND.name: dict(zip(stamps, zip(c, zeros, zeros)))}


def continuous_loop():
    """A conditionally stable loop, with a lower and an upper gain margin inside the grid:
    27 (s + 5)^2 / (s^3 (s/150 + 1)^2)."""
    lag = [1.0 / 150.0, 1.0]
    return control.tf(np.polymul([27.0], [1.0, 10.0, 25.0]),
                      np.polymul([1.0, 0.0, 0.0, 0.0], np.polymul(lag, lag)))


def test_the_margins_of_a_loop_with_both_gain_margins_are_python_controls():
    loop = continuous_loop()
    run = margins.run_response(synthetic_response(loop), PERIOD_NS)
    measured = margins.axis_margins(run, 0, PERIOD_S)
    gm, pm, _, w_180, w_c, _ = control.stability_margins(loop, returnall=True)
    lower = max(g for g in gm if g < 1.0)
    upper = min(g for g in gm if g > 1.0)
    assert measured.lower_gain_margin_db == pytest.approx(20 * math.log10(lower), abs=0.5)
    assert measured.upper_gain_margin_db == pytest.approx(20 * math.log10(upper), abs=0.5)
    assert measured.phase_margin_deg == pytest.approx(float(pm[0]), abs=2.0)
    assert measured.delay_margin_s == pytest.approx(math.radians(pm[0]) / w_c[0], rel=0.05)


def test_incoherent_lines_are_left_out_and_counted():
    clean = margins.run_response(synthetic_response(continuous_loop()), PERIOD_NS)
    noisy = margins.run_response(synthetic_response(continuous_loop(), noise_Nm=300.0),
                                 PERIOD_NS)
    assert np.all(clean.coherence[0] > 0.999)
    left_out = noisy.coherence[0] < margins.MIN_COHERENCE
    assert 0 < left_out.sum() < left_out.size
    measured = margins.axis_margins(noisy, 0, PERIOD_S)
    assert measured.lines_left_out == left_out.sum()
    assert measured.lines_used == (~left_out).sum()


def test_a_run_without_excitation_or_with_too_few_periods_is_refused():
    series = synthetic_response(continuous_loop())
    with pytest.raises(ValueError, match='no excitation'):
        margins.run_response({**series, contract.EXCITATION_TORQUE.name: {}}, PERIOD_NS)
    cut = {name: dict(sorted(values.items())[:1000]) for name, values in series.items()}
    with pytest.raises(ValueError, match='2 period'):
        margins.run_response(cut, PERIOD_NS)


def test_a_slow_log_chirp_gives_the_analytic_margins_too(module_pd_law):
    sweep = {'excitation_signal': 'chirp', 'excitation_start_s': 2.0,
             'excitation_duration_s': 20.0, 'excitation_min_hz': 0.5,
             'excitation_max_hz': 40.0}
    run = fly_response(pd_scenario(module_pd_law, 0, delay_steps=1, duration_s=22.0,
                                   window=sweep))
    assert run.excited_axes == (0,) and run.period_s == margins.SWEEP_SEGMENT_S
    measured = margins.axis_margins(run, 0, PERIOD_S)
    truth = analytic_margins(pd_loop(1), 0.5, 40.0)
    assert measured.phase_margin_deg == pytest.approx(truth['phase_margin_deg'], abs=2.0)
    assert measured.upper_gain_margin_db == pytest.approx(truth['upper_gain_margin_db'],
                                                          abs=0.5)
    assert measured.delay_margin_s == pytest.approx(truth['delay_margin_s'], rel=0.05)
    alpha, _, _ = control.disk_margins(pd_loop(1), 2 * math.pi * run.frequency_hz)
    assert measured.disk_margin == pytest.approx(alpha, rel=0.02)
