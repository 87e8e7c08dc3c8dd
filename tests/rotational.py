"""Rotational relations of the reentry vehicle, for the tests (pure numpy, no ROS).

An independent statement of what ``rlv_plant.six_dof`` integrates: the tests compare
the plant with it.

Angles alpha (attack), beta (sideslip), sigma (bank) in rad; p, q, r body
rates in the FRD body frame (rad/s). The full dynamics live in ``six_dof``.

Kinematics (control-oriented form of Wang, Zong, Tian 2014, eq. 3):
``Omega_dot = R(alpha, beta) @ omega`` with

    R = [[-cos(a) tan(b), 1, -sin(a) tan(b)],
         [ sin(a),        0, -cos(a)       ],
         [ cos(a) sec(b), 0,  sin(a) sec(b)]]

The trajectory coupling terms (rotation of the velocity vector) are added by
``six_dof``; with them switched off the plant reduces to this model.
"""

from __future__ import annotations

import math

import numpy as np

from rlv_common.reference_vehicle import NOMINAL_INERTIA_KGM2


def nominal_inertia_matrix() -> np.ndarray:
    """The reference vehicle's J0 as a 3x3 array (kg m^2), a fresh copy each call."""
    return np.array(NOMINAL_INERTIA_KGM2, dtype=float).reshape(3, 3)


def kinematics_matrix(alpha_rad: float, beta_rad: float) -> np.ndarray:
    """Matrix R mapping body rates (rad/s) to [alpha, beta, sigma] rates."""
    sa, ca = math.sin(alpha_rad), math.cos(alpha_rad)
    tb = math.tan(beta_rad)
    secb = 1.0 / math.cos(beta_rad)
    return np.array([
        [-ca * tb, 1.0, -sa * tb],
        [sa, 0.0, -ca],
        [ca * secb, 0.0, sa * secb],
    ])


def rotational_energy_J(inertia_kgm2: np.ndarray, body_rate_radps: np.ndarray) -> float:
    """Rotational kinetic energy 1/2 w' J w (J)."""
    return 0.5 * float(body_rate_radps @ inertia_kgm2 @ body_rate_radps)


def angular_momentum_norm(inertia_kgm2: np.ndarray, body_rate_radps: np.ndarray) -> float:
    """|J w| (kg m^2/s)."""
    return float(np.linalg.norm(inertia_kgm2 @ body_rate_radps))
