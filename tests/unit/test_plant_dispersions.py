"""The plant parameters campaigns disperse: inertia perturbation, aero scales,
disturbance phase."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rlv_common.params import ConfigurationError, validate_value
from rlv_common.reference_vehicle import NOMINAL_INERTIA_KGM2
from rlv_plant.aerodynamics import ScaledAerodynamics, load_default_aerodynamics
from rlv_plant.injections import (
    ReferenceSinusoidDisturbance,
    symmetric_from_elements,
    true_inertia,
)
from rlv_plant.plant_parameters import PARAMETERS, build_plant_model, environment_models

J0 = np.array(NOMINAL_INERTIA_KGM2, dtype=float).reshape(3, 3)
SPECS = {spec.name: spec for spec in PARAMETERS}


def defaults() -> dict:
    return {spec.name: spec.default for spec in PARAMETERS}


def test_inertia_perturbation_stays_symmetric_positive_definite():
    rng = np.random.default_rng(1)
    for _ in range(200):
        elements = rng.uniform(-1.0, 1.0, 6)          # the whole validated range
        inertia = true_inertia(J0, 0.2, None, elements)
        assert np.array_equal(inertia, inertia.T)
        assert np.all(np.linalg.eigvalsh(inertia) > 0.0)


def test_inertia_perturbation_first_order_and_zero():
    assert np.array_equal(true_inertia(J0, 0.2, None, [0.0] * 6), true_inertia(J0, 0.2))
    elements = np.array([1e-6, -2e-6, 3e-6, 1e-6, -1e-6, 2e-6])
    p = symmetric_from_elements(elements)
    expected = J0 + 0.5 * (p @ J0 + J0 @ p)
    assert np.allclose(true_inertia(J0, 0.0, None, elements), expected, rtol=0, atol=1e-5)
    # A pure moment perturbation on axis 1 scales J11 by exp(p11) (J0's x-z product aside).
    diagonal = true_inertia(np.diag(np.diag(J0)), 0.0, None, [0.1, 0, 0, 0, 0, 0])
    assert diagonal[0, 0] == pytest.approx(J0[0, 0] * math.exp(0.1), rel=1e-12)


def test_inertia_perturbation_is_validated():
    with pytest.raises(ConfigurationError, match='inertia_perturbation'):
        validate_value(SPECS['inertia_perturbation'], [0.0] * 5)
    with pytest.raises(ConfigurationError, match='above the maximum'):
        validate_value(SPECS['inertia_perturbation'], [2.0, 0, 0, 0, 0, 0])


def test_aerodynamic_scales_multiply_each_coefficient():
    base = load_default_aerodynamics()
    scaled = ScaledAerodynamics(base, 1.1, 0.9, 1.05)
    alpha, beta, mach = math.radians(8.0), math.radians(2.0), 10.0
    lift, drag, side = base.coefficients(alpha, beta, mach)
    assert scaled.coefficients(alpha, beta, mach) == (lift * 1.1, drag * 0.9, side * 1.05)
    values = dict(defaults(), aero_lift_scale=1.1, aero_drag_scale=0.9,
                  aero_side_force_scale=1.05)
    assert isinstance(environment_models(values)[1], ScaledAerodynamics)
    # Defaults leave the shipped tables themselves in place: the reference run is unchanged.
    assert not isinstance(environment_models(defaults())[1], ScaledAerodynamics)


def test_disturbance_phase_shifts_both_sines():
    plain = ReferenceSinusoidDisturbance(1.0e4)
    shifted = ReferenceSinusoidDisturbance(1.0e4, phase_rad=math.pi / 2)
    assert np.array_equal(ReferenceSinusoidDisturbance(1.0e4, phase_rad=0.0).torque_Nm(3.7),
                          plain.torque_Nm(3.7))
    t = 10.0
    expected = 1.0e4 * (1 + math.cos(math.pi * t / 125) + math.cos(math.pi * t / 250))
    assert shifted.torque_Nm(t) == pytest.approx(np.full(3, expected), rel=1e-12)
    values = dict(defaults(), disturbance_phase_deg=90.0)
    model = build_plant_model(values)
    assert model.disturbance_torque(t) == pytest.approx(np.full(3, expected), rel=1e-12)
