"""The pure plant model: injections, integration, physics checks, validity limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from non_ideal_pipelines import pipeline, symmetric_limit
from rotational import (
    angular_momentum_norm,
    kinematics_matrix,
    nominal_inertia_matrix,
    rotational_energy_J,
)

from rlv_common import torque_limit
from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_plant.aerodynamics import AnalyticAerodynamics, load_default_aerodynamics
from rlv_plant.atmosphere import atmosphere
from rlv_plant.injections import (
    ReferenceSinusoidDisturbance,
    StepDisturbance,
    make_disturbance,
    true_inertia,
)
from rlv_plant.non_ideal.actuator import Saturation, SlewLimit
from rlv_plant.plant_model import InvalidStateError, PlantConfig, PlantModel
from rlv_plant.six_dof import STATE_NAMES, SixDofModel, VehicleProperties, validate_inertia

J0 = nominal_inertia_matrix()


def test_kinematics_matrix_determinant_is_minus_sec_beta():
    for alpha, beta in [(0.1, 0.2), (-0.5, 0.7), (1.0, -0.3)]:
        assert math.isclose(np.linalg.det(kinematics_matrix(alpha, beta)), -1.0 / math.cos(beta),
                            rel_tol=1e-12)


def attitude_only(inertia, **kwargs):
    return PlantConfig(inertia_kgm2=inertia, translational=False, **kwargs)


def test_attitude_only_derivative_matches_the_vector_form():
    dynamics = SixDofModel(1.2 * J0, VehicleProperties(), translational=False)
    state = np.zeros(12)
    state[0], state[3] = 6.4e6, 3000.0
    state[6:] = [0.1, 0.05, 0.2, 0.3, -0.2, 0.1]
    torque = np.array([1e5, -2e5, 3e4])
    omega = state[9:]
    expected = np.concatenate((kinematics_matrix(0.1, 0.05) @ omega,
                               np.linalg.solve(1.2 * J0,
                                               torque - np.cross(omega, 1.2 * J0 @ omega))))
    np.testing.assert_allclose(dynamics.derivative(state, torque)[6:], expected, rtol=1e-12,
                               atol=1e-15)
    assert not dynamics.derivative(state, torque)[:6].any()


def test_torque_free_motion_conserves_energy_and_momentum():
    model = PlantModel(attitude_only(J0, initial_attitude_rad=np.zeros(3),
                                     initial_body_rate_radps=np.array([0.05, 0.1, -0.08])))
    energy0 = rotational_energy_J(J0, model.body_rate_radps)
    momentum0 = angular_momentum_norm(J0, model.body_rate_radps)
    for step in range(1000):   # 10 s at 100 Hz
        model.advance(step * 0.01, 0.01, np.zeros(3))
    assert abs(rotational_energy_J(J0, model.body_rate_radps) / energy0 - 1) < 1e-9
    assert abs(angular_momentum_norm(J0, model.body_rate_radps) / momentum0 - 1) < 1e-9


def test_rk4_converges_with_fourth_order():
    def end_state(substeps):
        model = PlantModel(attitude_only(1.2 * J0,
                                         initial_attitude_rad=np.radians([2.0, 1.0, 5.0]),
                                         disturbance=ReferenceSinusoidDisturbance(),
                                         integration_substeps=substeps))
        for step in range(200):
            torque = 2e5 * np.array([math.sin(step * 0.05), math.cos(step * 0.03), 0.3])
            model.advance(step * 0.01, 0.01, torque)
        return model.state.copy()
    coarse, fine, finest = end_state(2), end_state(4), end_state(8)
    ratio = np.linalg.norm(coarse - fine) / np.linalg.norm(fine - finest)
    assert 12.0 < ratio < 20.0   # 2^4 = 16 for a fourth-order method


def test_symmetric_and_asymmetric_limits():
    limit = Saturation(symmetric_limit(TORQUE_LIMIT_NM))
    np.testing.assert_array_equal(limit.apply(np.array([4e5, -5e5, 1e5]), 0.0, 0.01),
                                  [TORQUE_LIMIT_NM, -TORQUE_LIMIT_NM, 1e5])
    asym = Saturation(torque_limit.resolve('asymmetric', [1e5, 2e5, 3e5], [-1e5, -2e5, -3e5]))
    np.testing.assert_array_equal(asym.apply(np.array([-9e5, 9e5, 0.0]), 0.0, 0.01),
                                  [-1e5, 2e5, 0.0])
    unlimited = pipeline(torque_limit_mode='none')
    assert 'saturation' not in unlimited.names
    np.testing.assert_array_equal(unlimited.applied_torque(np.array([1e9, 0, 0]), 0.0, 0.01),
                                  [1e9, 0, 0])
    with pytest.raises(ValueError, match='lower < 0 < upper'):
        symmetric_limit(-1.0)
    with pytest.raises(ValueError, match='lower < 0 < upper'):
        torque_limit.resolve('asymmetric', [2, 2, 2], [1, 1, 1])


def test_reference_disturbance_values_and_bound():
    disturbance = ReferenceSinusoidDisturbance()
    np.testing.assert_allclose(disturbance.torque_Nm(0.0), [1e4] * 3)
    np.testing.assert_allclose(disturbance.torque_Nm(62.5),
                               [1e4 * (2 + math.sin(math.pi / 4))] * 3)
    samples = np.array([disturbance.torque_Nm(t)[0] for t in np.linspace(0, 500, 5001)])
    assert samples.max() <= 3e4 and samples.min() >= -1e4 - 1e-6
    step = StepDisturbance([1.0, 2.0, 3.0], 5.0)
    assert not step.torque_Nm(4.99).any() and step.torque_Nm(5.0)[2] == 3.0
    with pytest.raises(ValueError, match='unknown disturbance model'):
        make_disturbance('gusty')


def test_inertia_error_scale_and_matrix():
    extra = np.zeros((3, 3))
    extra[0, 0] = 1000.0
    inertia = true_inertia(J0, 0.2, extra)
    assert math.isclose(inertia[0, 0], 1.2 * J0[0, 0] + 1000.0)
    assert math.isclose(inertia[0, 2], 1.2 * J0[0, 2])


def test_invalid_states_end_with_a_reason():
    with pytest.raises(InvalidStateError, match='sideslip'):
        PlantModel(PlantConfig(inertia_kgm2=J0, initial_attitude_rad=np.radians([0, 85, 0])))
    model = PlantModel(PlantConfig(inertia_kgm2=J0, initial_attitude_rad=np.zeros(3)))
    with pytest.raises(InvalidStateError, match='not finite'):
        model.advance(0.0, 0.01, np.array([math.nan, 0.0, 0.0]))
    with pytest.raises(InvalidStateError, match='below 0'):
        PlantModel(PlantConfig(inertia_kgm2=J0, initial_attitude_rad=np.zeros(3),
                               initial_altitude_m=-10.0))
    with pytest.raises(InvalidStateError, match='flight-path angle'):
        PlantModel(PlantConfig(inertia_kgm2=J0, initial_attitude_rad=np.zeros(3),
                               initial_flight_path_rad=math.radians(-89.0)))
    with pytest.raises(ValueError, match='positive definite'):
        validate_inertia(-J0)


def test_an_angle_of_attack_outside_the_aerodynamic_data_stops_the_run():
    tables = load_default_aerodynamics()
    low, high = tables.alpha_range_deg
    assert (low, high) == (-10.0, 40.0)

    def plant(alpha_deg, rate_degps=0.0, **switches):
        return PlantModel(PlantConfig(
            inertia_kgm2=J0, initial_attitude_rad=np.radians([alpha_deg, 0.0, 0.0]),
            initial_body_rate_radps=np.radians([0.0, rate_degps, 0.0]),
            aerodynamics=tables, atmosphere=atmosphere, **switches))

    with pytest.raises(InvalidStateError, match=r'angle of attack 41\.0 deg left .* -10\.\.40'):
        plant(41.0)
    model = plant(39.9, rate_degps=20.0)         # pitching up through the table's edge
    with pytest.raises(InvalidStateError, match='angle of attack 40.1 deg'):
        model.advance(0.0, 0.01, np.zeros(3))
    # No aerodynamic forces (or a model with no stated range): no data to leave.
    plant(60.0, aerodynamic_forces=False)
    PlantModel(PlantConfig(inertia_kgm2=J0, initial_attitude_rad=np.radians([60.0, 0, 0]),
                           aerodynamics=AnalyticAerodynamics(), atmosphere=atmosphere))


def test_torque_rate_limit_slews_the_applied_torque():
    chain = pipeline(torque_rate_limit_Nmps=1e6)         # the default limit: 3e5 N m
    applied = [chain.applied_torque(np.array([5e5, -5e5, 1e3]), 0.0, 0.01) for _ in range(40)]
    np.testing.assert_allclose(applied[0], [1e4, -1e4, 1e3])      # 1e6 N m/s * 10 ms
    np.testing.assert_allclose(applied[9], [1e5, -1e5, 1e3])
    np.testing.assert_allclose(applied[-1], [TORQUE_LIMIT_NM, -TORQUE_LIMIT_NM, 1e3])  # the limit
    with pytest.raises(ValueError, match='positive'):
        SlewLimit(0.0)


def test_band_limited_random_disturbance_is_seeded_smooth_and_scaled():
    from rlv_plant.injections import BandLimitedRandomDisturbance
    first = BandLimitedRandomDisturbance(1e4, 1.0, seed=7)
    second = BandLimitedRandomDisturbance(1e4, 1.0, seed=7)
    other = BandLimitedRandomDisturbance(1e4, 1.0, seed=8)
    times = np.arange(0.0, 200.0, 0.01)
    # Query order and density do not change the history.
    late_first = second.torque_Nm(150.0)
    a = np.array([first.torque_Nm(t) for t in times])
    b = np.array([second.torque_Nm(t) for t in times])
    assert np.array_equal(a, b) and np.array_equal(first.torque_Nm(150.0), late_first)
    assert not np.allclose(a, np.array([other.torque_Nm(t) for t in times]))
    assert 0.7e4 < a.std() < 1.3e4                       # stationary std as asked
    lag1 = [np.corrcoef(a[:-1, axis], a[1:, axis])[0, 1] for axis in range(3)]
    assert min(lag1) > 0.9, 'band-limited: neighbouring 10 ms samples are correlated'
    assert abs(np.corrcoef(a[:, 0], a[:, 1])[0, 1]) < 0.2, 'axes are independent'


def test_rk4_step_halving_changes_the_20s_six_dof_end_state_little():
    """Full 6-DOF with atmosphere and aerodynamic tables, torque history fixed: it cancels
    the disturbance's sampled value and adds small sinusoids, so the vehicle stays inside
    the tables (alpha 9-11 deg, beta < 7 deg: no clamped query, no validity stop)."""
    from rlv_plant.atmosphere import MAX_ALTITUDE_M

    disturbance = ReferenceSinusoidDisturbance()

    def end_state(substeps):
        tables = load_default_aerodynamics()
        model = PlantModel(PlantConfig(
            inertia_kgm2=1.2 * J0, initial_attitude_rad=np.radians([10.0, 0.0, 20.0]),
            disturbance=disturbance, integration_substeps=substeps,
            atmosphere=atmosphere, aerodynamics=tables, atmosphere_top_m=MAX_ALTITUDE_M))
        for step in range(2000):
            t = step * 0.01
            torque = -disturbance.torque_Nm(t) + np.array(
                [4e3 * math.sin(0.8 * t), 3e3 * math.cos(0.5 * t), -2e3 * math.sin(0.3 * t)])
            model.advance(t, 0.01, torque)
        assert tables.out_of_range_queries == 0
        return model.state.copy()
    coarse, fine = end_state(10), end_state(20)          # 1 ms and 0.5 ms RK4 steps
    print("RK4 halving: |delta end state| =", dict(zip(STATE_NAMES, np.abs(coarse - fine))))
    difference = np.abs(coarse - fine)
    assert difference[0] < 1e-6, f'altitude changed by {difference[0]} m'
    assert difference[3] < 1e-8, f'speed changed by {difference[3]} m/s'
    assert np.degrees(difference[[1, 2, 4, 5, 6, 7, 8]]).max() < 1e-9
    assert np.degrees(difference[9:12]).max() < 1e-9
