"""Integration error budget, exact disturbances, compiled vs pure-Python plant (issue 12).

Closed loop without ROS: the reference scenario's plant (case2: 20 % inertia
error, 3e5 N m limit) flown by CABFTSMC on the reference guidance for 20 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from rlv_controller.laws import make_law
from rlv_guidance.command_profile import reference_profile
from rlv_plant.plant_parameters import PARAMETERS, build_plant_model

PERIOD_S = 0.01
REFERENCE_SUBSTEPS = 40                 # 0.25 ms RK4 at 100 Hz
ATTITUDE_BUDGET_RAD = 1e-6
ALTITUDE_BUDGET_M = 1e-2
SPEED_BUDGET_MPS = 1e-4


def fly(substeps: int, duration_s: float = 20.0, **plant) -> np.ndarray:
    """States at every step of the closed loop (steps + 1, 12)."""
    values = {spec.name: spec.default for spec in PARAMETERS}
    values.update({'torque_limit_mode': 'symmetric', 'inertia_error_scale': 0.2,
                   'disturbance_model': 'reference_sinusoid',
                   'integration_substeps': substeps, **plant})
    model = build_plant_model(values)
    law = make_law('cabftsmc', {'torque_limit_Nm': 3e5},
                   np.array(values['nominal_inertia_kgm2']).reshape(3, 3), PERIOD_S)
    profile = reference_profile()
    steps = int(round(duration_s / PERIOD_S))
    states = np.empty((steps + 1, 12))
    states[0] = model.state
    for step in range(steps):
        time_s = step * PERIOD_S
        output = law.step(model.attitude_rad.copy(), model.body_rate_radps.copy(),
                          profile.command_at(time_s))
        model.advance(time_s, PERIOD_S,
                      model.non_ideal.applied_torque(output.torque_Nm, time_s, PERIOD_S))
        states[step + 1] = model.state
    return states


def errors(states, reference):
    return (np.abs(states[:, 6:9] - reference[:, 6:9]).max(),
            np.abs(states[:, 0] - reference[:, 0]).max(),
            np.abs(states[:, 3] - reference[:, 3]).max())


def test_default_substep_meets_the_error_budget_over_the_reference():
    default = next(spec.default for spec in PARAMETERS if spec.name == 'integration_substeps')
    attitude, altitude, speed = errors(fly(default), fly(REFERENCE_SUBSTEPS))
    assert attitude < ATTITUDE_BUDGET_RAD
    assert altitude < ALTITUDE_BUDGET_M
    assert speed < SPEED_BUDGET_MPS


def test_the_random_disturbance_stays_exact_at_any_substep():
    # Its 1 ms sample grid cuts the period, so 10 ms sub-steps never straddle a kink.
    plant = {'disturbance_model': 'band_limited_random', 'disturbance_random_std_Nm': 2e5,
             'disturbance_random_bandwidth_hz': 20.0, 'disturbance_random_seed': 7}
    attitude, altitude, speed = errors(fly(1, 5.0, **plant), fly(REFERENCE_SUBSTEPS, 5.0, **plant))
    assert attitude < ATTITUDE_BUDGET_RAD
    assert altitude < ALTITUDE_BUDGET_M
    assert speed < SPEED_BUDGET_MPS


def test_a_step_disturbance_is_cut_at_its_time():
    values = {spec.name: spec.default for spec in PARAMETERS}
    values.update(disturbance_model='step', disturbance_constant_Nm=[1e5, 0.0, 0.0],
                  disturbance_step_time_s=0.0137)
    model = build_plant_model(values)
    assert model.config.disturbance.breakpoints_s(0.01, 0.02) == [0.0137]
    assert model.config.disturbance.breakpoints_s(0.02, 0.03) == []


@pytest.mark.parametrize('plant', [{}, {'aero_lift_scale': 1.13, 'aero_drag_scale': 0.91,
                                           'aero_side_force_scale': 1.07}],
                         ids=['reference', 'scaled_aerodynamics'])
def test_compiled_and_pure_python_paths_give_identical_states(plant):
    pytest.importorskip('numba')
    values = {spec.name: spec.default for spec in PARAMETERS}
    assert build_plant_model(dict(values, kernel='compiled', **plant)).compiled is not None
    compiled = fly(1, 5.0, kernel='compiled', **plant)
    assert np.array_equal(compiled, fly(1, 5.0, kernel='python', **plant))
    if plant:
        assert not np.array_equal(compiled, fly(1, 5.0, kernel='compiled'))


def test_the_compiled_path_serves_the_reference_plant_and_hands_edge_cases_back():
    pytest.importorskip('numba')
    values = {spec.name: spec.default for spec in PARAMETERS}
    model = build_plant_model(dict(values, kernel='compiled'))
    assert model.compiled is not None
    # Outside the aerodynamic table the kernel declines; the Python path clamps and reports.
    state = model.state.copy()
    state[6] = np.radians(60.0)
    torque = np.zeros((1, 3, 3))
    ok, _ = model.compiled.integrate(state, torque, 1, PERIOD_S)
    assert not ok
    assert build_plant_model(dict(values, kernel='python')).compiled is None
    with pytest.raises(ValueError, match='fortran'):
        build_plant_model(dict(values, kernel='fortran'))
