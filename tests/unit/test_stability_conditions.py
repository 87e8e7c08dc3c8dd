"""The paper's stability conditions against a scenario (issue 25, item 5):
``rlv_analysis.reproduction.conditions`` against independently computed truths, and on
recorded direct-engine runs where a condition must hold or must fail. No ROS graph."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from rotational import nominal_inertia_matrix
from scipy import signal

from rlv_analysis.reproduction import condition_rows, conditions

J0 = nominal_inertia_matrix()


def test_the_reference_disturbance_bounds_hold_for_every_time_and_phase():
    amplitude = 1.0e4
    bound, rate_bound = conditions.reference_disturbance_bound(amplitude)
    t = np.linspace(0.0, 1000.0, 400001)
    for phase in (0.0, 0.7, math.pi):
        d = amplitude * (1 + np.sin(np.pi * t / 125 + phase) + np.sin(np.pi * t / 250 + phase))
        assert np.abs(d).max() <= bound
        assert np.abs(np.gradient(d, t)).max() <= rate_bound
    assert bound == 3.0e4 and math.isclose(rate_bound, 1.0e4 * math.pi * 3.0 / 250.0)


def test_the_lumped_uncertainty_of_a_scaled_inertia_is_the_closed_form():
    rng = np.random.default_rng(3)
    rate, torque, disturbance = (rng.normal(0, s, (50, 3)) for s in (0.3, 2e5, 2e4))
    delta = conditions.lumped_uncertainty(J0, 1.2 * J0, torque, disturbance, rate)
    closed_form = np.linalg.solve(J0, ((disturbance - 0.2 * torque) / 1.2).T).T
    np.testing.assert_allclose(delta, closed_form, rtol=1e-9, atol=1e-12)
    # The controller's model is exact: nothing is left, whatever the rate.
    assert np.abs(conditions.lumped_uncertainty(J0, J0, torque, 0 * disturbance, rate)).max() \
        < 1e-12


def test_the_lumped_bound_is_the_worst_corner():
    d_max, u_max, scale = 3.0e4, 3.0e5, 0.2
    bound = conditions.lumped_bound(J0, scale, d_max, u_max)
    rng = np.random.default_rng(4)
    d = rng.uniform(-d_max, d_max, (2000, 3))
    u = rng.uniform(-u_max, u_max, (2000, 3))
    samples = np.abs(np.linalg.solve(J0, (d - scale * u).T).T) / (1 + scale)
    assert np.all(samples <= bound)
    signs = np.sign(np.linalg.inv(J0)[0])
    corner = np.linalg.solve(J0, d_max * signs - scale * (-u_max * signs)) / (1 + scale)
    assert math.isclose(abs(corner[0]), bound[0], rel_tol=1e-12)


@pytest.mark.parametrize('damping', [0.5, 0.8, 1.0, 2.0])
def test_the_filter_error_gain_bounds_the_simulated_error(damping):
    w = 50.0
    gain = conditions.filter_error_gain(w, damping)
    if damping >= 1.0:
        assert math.isclose(gain, 2.0 * damping / w, rel_tol=1e-4)     # monotone: exact
    else:
        assert gain > 2.0 * damping / w                                 # overshoot adds
    t = np.linspace(0.0, 10.0, 100001)
    command = 0.2 * np.sin(3.0 * t) + 0.1 * np.sin(11.0 * t + 1.0) + 0.05 * t
    _, x1, _ = signal.lsim(([w * w], [1.0, 2.0 * damping * w, w * w]), command, t)
    rate_sup = np.abs(np.gradient(command, t)).max()
    later = t > 1.0        # the zero initial state is not the command's: left out
    assert np.abs(command - x1)[later].max() <= gain * rate_sup
    assert np.abs(command - x1)[later].max() >= 0.2 * gain * rate_sup    # not a loose bound


def test_odd_ratios():
    assert conditions.odd_ratio(5, 7) and conditions.odd_ratio(1, 3)
    assert not conditions.odd_ratio(4, 7) and not conditions.odd_ratio(7, 5)
    assert not conditions.odd_ratio(7, 7)


def recorded(tmp_path, name, **gains):
    from rlv_analysis.run_record import load_run
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=3.0,
                                         controller_gains=gains)
    run_dir = str(tmp_path / name)
    outcome = engines.fly_scenario(scenario, run_dir, engine=engines.DIRECT, report=False)
    assert outcome.failure is None, outcome.failure
    return {row.assumption: row for row in condition_rows.law_conditions(
        SimpleNamespace(record=load_run(run_dir)))}


def test_a_switching_gain_that_dominates_the_uncertainty_holds_and_the_shipped_one_not(
        tmp_path):
    shipped = recorded(tmp_path, 'shipped')
    assert shipped['Assumption 8'].holds is False
    assert shipped['Assumption 8'].available < shipped['Assumption 8'].required
    dominating = recorded(tmp_path, 'dominating', k3=[1.0, 1.0, 1.0])
    assert dominating['Assumption 8'].holds is True
    # The requirement is the scenario's, not the gain's: nearly the same in both runs.
    assert dominating['Assumption 8'].required == pytest.approx(
        shipped['Assumption 8'].required, rel=0.5)
    assert shipped['Assumption 1'].required == 3.0e4 and shipped['Assumption 1'].holds
    assert shipped['Sections 3.1, 3.2'].holds
    # Levant's constant: the shipped L holds on Case 2; one below |e1''| does not.
    assert shipped['Remark 10'].holds is True
    small = recorded(tmp_path, 'small_lipschitz', attitude_differentiator_lipschitz=0.01)
    assert small['Remark 10'].holds is False


def test_a_condition_is_judged_at_each_instant_not_peak_against_peak():
    """The requirement peaks early (2 at t = 1 s), the estimate late (3 at t = 9 s): peak
    against peak it "holds", at the same instant it does not - for 1 s of the 10."""
    t = np.linspace(0.0, 10.0, 1001)
    required = np.where((t >= 0.5) & (t < 1.5), 2.0, 0.05)
    estimate = 0.3 * t                               # 0.3 at t = 1 s, 3 at t = 10 s
    row = conditions.judged_in_time('law', 'A', 'r', t, required,
                                    conditions.switching_gain([0.1, 0.2, 0.3], estimate),
                                    'u', '')
    assert row.holds is False
    assert row.share == pytest.approx(0.9, abs=0.002)
    assert row.required == 2.0 and row.available == pytest.approx(0.1 + 0.3 * 0.5)
    assert 'least margin at t = 0.50 s' in row.note
    # Dominated at every instant: holds, share 1; unknown samples are not judged.
    held = conditions.judged_in_time('law', 'A', 'r', t, required, required + 0.01, 'u', '')
    assert held.holds is True and held.share == 1.0
    unknown = conditions.judged_in_time('law', 'A', 'r', t, np.full(t.size, np.nan),
                                        required, 'u', '')
    assert unknown.holds is None and unknown.share is None


def test_the_model_simplification_term_is_the_plants_attitude_rate_less_r_omega(tmp_path):
    """Delta_Omega from the plant's equations at the recorded states, against an
    independent truth: the recorded attitude differentiated numerically, less R omega."""
    from rlv_analysis.run_record import load_run
    from rlv_sil import engines
    from rlv_sil import scenario as scenarios
    scenario = scenarios.apply_overrides(scenarios.load_scenario('case2'), duration_s=4.0)
    run_dir = str(tmp_path / 'run')
    assert engines.fly_scenario(scenario, run_dir, engine=engines.DIRECT,
                                report=False).failure is None
    record = load_run(run_dir)
    series = record.series
    from_plant = condition_rows.plant_attitude_rate(record)
    numeric = conditions.derivative(series.time_s, series.attitude_rad)
    later = series.time_s >= 2.0            # past the transient's torque steps
    assert np.abs(from_plant - numeric)[later].max() < 1e-4
    delta_omega = conditions.model_simplification(from_plant, series.attitude_rad,
                                                  series.body_rate_radps)
    # Lift and gravity turn the velocity frame by ~g/V ~ 3e-3 rad/s at 40 km, 3000 m/s.
    assert 5e-4 < np.abs(delta_omega[later]).max() < 1e-2
    rows = {row.assumption: row for row in condition_rows.law_conditions(
        SimpleNamespace(record=record))}
    assert rows['Assumption 2'].required == pytest.approx(np.abs(delta_omega).max())
    assert 0.0 < rows['Assumption 3'].share <= 1.0
    assert rows['Assumption 7'].share < 1.0          # Case 2 saturates: β̂ϑ < 1 then
