"""The loop-break excitation at the plant input (issue 34; no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from non_ideal_pipelines import PERIOD_S, pipeline, run_torques

from rlv_common import contract
from rlv_common.params import ConfigurationError
from rlv_plant.non_ideal import excitation
from rlv_sil import scenario as scenarios
from rlv_sil.engines import direct

MULTISINE = {'excitation_signal': 'multisine', 'excitation_amplitude_Nm': [2.0e3, 0.0, 500.0],
             'excitation_start_s': 1.0, 'excitation_duration_s': 6.0,
             'excitation_period_s': 2.0, 'excitation_min_hz': 0.5, 'excitation_max_hz': 20.0,
             'excitation_lines': 12, 'torque_limit_mode': 'none'}
IN_SCENARIO = {key: value for key, value in MULTISINE.items() if key != 'torque_limit_mode'}


def pipeline_of(**rows):
    """The pipeline of ``rows`` in a 10 s run."""
    return pipeline(duration_s=10.0, **rows)


def excitation_of(chain, steps: int) -> np.ndarray:
    """The excitation each step adds to a zero command (NaN outside the window)."""
    values = []
    for step in range(steps):
        chain.applied_torque(np.zeros(3), step * PERIOD_S, PERIOD_S)
        values.append(chain.excitation_Nm if chain.excitation_Nm is not None
                      else np.full(3, np.nan))
    return np.array(values)


def test_off_by_default_and_with_a_zero_amplitude():
    assert not pipeline().excites
    assert 'loop_break_excitation' not in pipeline(
        excitation_signal='multisine', excitation_amplitude_Nm=0.0).names


def test_the_multisine_is_added_in_its_window_only_periodic_with_its_peak():
    chain = pipeline_of(**MULTISINE)
    assert chain.names == ('loop_break_excitation',)
    values = excitation_of(chain, 1000)
    window = ~np.isnan(values[:, 0])
    assert np.flatnonzero(window).tolist() == list(range(100, 700))
    inside = values[window]
    assert np.max(np.abs(inside[:, 0])) == pytest.approx(2.0e3, rel=1e-12)
    assert np.max(np.abs(inside[:, 2])) == pytest.approx(500.0, rel=1e-12)
    assert np.all(inside[:, 1] == 0.0)
    np.testing.assert_array_equal(inside[:200], inside[200:400])      # 2 s = 200 steps
    np.testing.assert_array_equal(inside[:200], inside[400:600])
    # added to the command: u = c + d
    command = np.tile([1.0e4, -2.0e4, 3.0e4], (1000, 1))
    applied = run_torques(pipeline_of(**MULTISINE), command)
    np.testing.assert_array_equal(applied[window], command[window] + inside)
    np.testing.assert_array_equal(applied[~window], command[~window])


def test_the_multisine_holds_its_lines_alone_with_schroeder_phases():
    chain = pipeline_of(**MULTISINE)
    one_period = excitation_of(chain, 300)[100:300, 0]
    spectrum = np.fft.rfft(one_period)
    # the lines asked: log-spaced over 0.5..20 Hz, rounded to harmonics of 1/2 s
    asked = np.geomspace(0.5, 20.0, 12) * 2.0
    harmonics = sorted({int(round(value)) for value in asked})
    assert excitation.multisine_harmonics(0.5, 20.0, 2.0, 12) == harmonics
    power = np.abs(spectrum) ** 2
    assert np.flatnonzero(power > 1e-12 * power.max()).tolist() == harmonics
    lines = spectrum[harmonics]
    np.testing.assert_allclose(np.abs(lines), np.abs(lines[0]), rtol=1e-9)   # equal amplitudes
    count = len(harmonics)
    schroeder = np.array([-math.pi * k * (k - 1) / count for k in range(1, count + 1)])
    np.testing.assert_allclose(np.angle(lines * np.exp(-1j * schroeder)), 0.0, atol=1e-9)


def test_the_chirp_sweeps_logarithmically_over_the_window():
    chain = pipeline(excitation_signal='chirp', excitation_amplitude_Nm=[0.0, 100.0, 0.0],
                     excitation_start_s=0.5, excitation_duration_s=4.0, excitation_min_hz=0.5,
                     excitation_max_hz=8.0, duration_s=5.0)
    values = excitation_of(chain, 500)[:, 1]
    window = values[50:450]
    assert np.all(np.isnan(values[:50])) and np.all(np.isnan(values[450:]))
    scale_s = 4.0 / math.log(16.0)
    time_s = np.arange(400) * PERIOD_S
    truth = 100.0 * np.sin(2 * np.pi * 0.5 * scale_s * np.expm1(time_s / scale_s))
    np.testing.assert_allclose(window, truth, atol=1e-9)


@pytest.mark.parametrize('rows,message', [
    ({'excitation_duration_s': 5.0}, 'whole number'),
    ({'excitation_min_hz': 0.2}, "below the period's resolution"),
    ({'excitation_max_hz': 60.0}, 'half the control rate'),
    ({'excitation_start_s': 5.0}, 'ends after the run'),
    ({'excitation_period_s': 0.015}, 'whole number of control periods'),
])
def test_a_window_or_grid_the_signal_cannot_take_is_refused_in_one_line(rows, message):
    with pytest.raises(ValueError, match=message):
        pipeline_of(**{**MULTISINE, **rows})
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=10.0,
                                         plant={**IN_SCENARIO, **rows})
    with pytest.raises(ConfigurationError, match=message) as error:
        direct.fly(scenarios.resolve_run(scenario, '', scenarios.GRAPH_ROLES))
    assert '\n' not in str(error.value)


def test_an_out_of_range_amplitude_is_refused_by_the_table():
    with pytest.raises(ConfigurationError, match='excitation_amplitude_Nm'):
        scenarios.resolve_run(scenarios.apply_overrides(
            scenarios.load_scenario('case2'), plant={'excitation_amplitude_Nm': -1.0}), '',
            scenarios.GRAPH_ROLES)


def test_a_direct_run_records_the_excitation_with_the_steps_stamp():
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=10.0,
                                         torque_limit='none', plant=IN_SCENARIO)
    code, failure, recording = direct.fly(scenarios.resolve_run(scenario, '',
                                                                scenarios.GRAPH_ROLES))
    assert code == 0, failure
    recorded = recording.stamped[contract.EXCITATION_TORQUE.name]
    stamps = sorted(recorded)
    assert stamps == [step * 10_000_000 for step in range(100, 700)]
    commanded = recording.stamped[contract.TORQUE_COMMAND.name]
    applied = recording.stamped[contract.APPLIED_TORQUE.name]
    for stamp in stamps:      # no limit, ideal actuator: what acts is c + d, bit for bit
        assert applied[stamp] == tuple(np.add(commanded[stamp], recorded[stamp]).tolist())
    assert recording.counts[contract.EXCITATION_TORQUE.name] == 600
