"""Independent physics checks of the 6-DOF plant (no ROS).

(a) With aerodynamics and Earth rotation off the specific orbital energy
    V^2/2 - mu/r is conserved.
(c) alpha, beta, sigma and the trajectory states propagated by the plant's
    spherical / aerodynamic-angle equations agree with those recomputed from
    an independent Cartesian integration in inertial axes: position and
    velocity vectors plus a body attitude quaternion driven by the same body
    rates, with lift, drag and side force built from the quaternion and the
    velocity vector. A sign error in the kinematics or in the force directions
    shows up as a large discrepancy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from frames import (
    aerodynamic_angles_from_body_and_velocity,
    body_from_velocity_frame,
    dcm_to_quaternion,
    ned_from_ecef,
    quaternion_rate,
    quaternion_to_dcm,
    rot_x,
    rot_y,
    rot_z,
    velocity_frame_from_ned,
)
from rotational import nominal_inertia_matrix

from rlv_plant import six_dof
from rlv_plant.integrators import rk4_step
from rlv_plant.six_dof import SixDofModel, VehicleProperties

J0 = nominal_inertia_matrix()
MU, RE, OMEGA = six_dof.EARTH_MU_M3PS2, six_dof.EARTH_RADIUS_M, six_dof.EARTH_RATE_RADPS


@dataclass
class ExponentialAir:
    density_kgpm3: float
    speed_of_sound_mps: float


def exponential_atmosphere(altitude_m: float) -> ExponentialAir:
    return ExponentialAir(1.225 * math.exp(-altitude_m / 7200.0), 300.0)


class SimpleAero:
    """Test-local coefficients, with a side force so its sign is checked too."""

    def coefficients(self, alpha, beta, mach):
        return 0.6203 * alpha, 0.6450 * alpha ** 2 + 0.0043378 * alpha + 0.003772, -0.5 * beta

    def moment_coefficients(self, alpha, beta, mach):
        return 0.0, 0.0, 0.0


def prescribed_body_rate(time_s: float) -> np.ndarray:
    """A manoeuvre with roll, pitch and yaw (rad/s)."""
    return np.array([0.15 * math.sin(0.9 * time_s), 0.04 * math.cos(0.5 * time_s),
                     0.05 * math.sin(0.7 * time_s + 0.3)])


def prescribed_body_acceleration(time_s: float) -> np.ndarray:
    return np.array([0.135 * math.cos(0.9 * time_s), -0.02 * math.sin(0.5 * time_s),
                     0.035 * math.cos(0.7 * time_s + 0.3)])


def torque_for_prescribed_rate(time_s: float) -> np.ndarray:
    omega = prescribed_body_rate(time_s)
    return J0 @ prescribed_body_acceleration(time_s) + np.cross(omega, J0 @ omega)


def test_orbital_energy_is_conserved_without_aerodynamics_and_rotation():
    dynamics = SixDofModel(J0, VehicleProperties(), translational=True, earth_rotation=False,
                           aerodynamic_forces=False)
    state = np.zeros(12)
    state[[0, 3, 4, 5]] = RE + 40_000.0, 3000.0, math.radians(-1.0), math.radians(45.0)
    state[6:9] = np.radians([2.0, 1.0, 5.0])
    energy = lambda x: 0.5 * x[3] ** 2 - MU / x[0]  # noqa: E731
    initial = energy(state)
    for step in range(20_000):          # 200 s at 10 ms
        state = rk4_step(lambda t, x: dynamics.derivative(x, np.zeros(3)), step * 0.01,
                         state, 0.01)
    assert state[0] - RE < 40_000.0 - 1000.0, 'the vehicle actually fell'
    assert abs(energy(state) / initial - 1.0) < 1e-10


def cartesian_derivative(time_s, x, vehicle: VehicleProperties, aero: SimpleAero):
    """Inertial position (3), inertial velocity (3), quaternion C_BI (4)."""
    position, velocity, quaternion = x[0:3], x[3:6], x[6:10]
    c_bi = quaternion_to_dcm(quaternion)
    earth_rate = np.array([0.0, 0.0, OMEGA])
    air_velocity = velocity - np.cross(earth_rate, position)      # Earth-relative, inertial axes
    air_body = c_bi @ air_velocity
    speed = np.linalg.norm(air_body)
    alpha = math.atan2(air_body[2], air_body[0])
    beta = math.asin(air_body[1] / speed)
    altitude = np.linalg.norm(position) - RE
    air = exponential_atmosphere(altitude)
    cl, cd, cy = aero.coefficients(alpha, beta, speed / air.speed_of_sound_mps)
    qs = 0.5 * air.density_kgpm3 * speed ** 2 * vehicle.reference_area_m2
    # Wind axes: x along the air velocity; C_BW = Ry(alpha) Rz(-beta).
    c_bw = rot_y(alpha) @ rot_z(-beta)
    force_wind = np.array([-qs * cd, qs * cy, -qs * cl])
    force_inertial = c_bi.T @ c_bw @ force_wind
    radius = np.linalg.norm(position)
    acceleration = -MU * position / radius ** 3 + force_inertial / vehicle.mass_kg
    quaternion_dot = quaternion_rate(quaternion, prescribed_body_rate(time_s))
    return np.concatenate((velocity, acceleration, quaternion_dot))


def spherical_from_cartesian(time_s, x):
    """(alt, lon, lat, V, gamma, chi, alpha, beta, sigma) from the Cartesian state."""
    position, velocity, quaternion = x[0:3], x[3:6], x[6:10]
    c_ei = rot_z(OMEGA * time_s)                    # Earth frame rotated by Omega t
    position_e = c_ei @ position
    radius = np.linalg.norm(position_e)
    latitude = math.asin(position_e[2] / radius)
    longitude = math.atan2(position_e[1], position_e[0])
    c_ni = ned_from_ecef(latitude, longitude) @ c_ei
    air_velocity = velocity - np.cross([0.0, 0.0, OMEGA], position)
    v_ned = c_ni @ air_velocity
    speed = np.linalg.norm(v_ned)
    gamma = math.asin(-v_ned[2] / speed)
    chi = math.atan2(v_ned[1], v_ned[0])
    c_bv = quaternion_to_dcm(quaternion) @ c_ni.T @ velocity_frame_from_ned(gamma, chi).T
    alpha, beta, sigma = aerodynamic_angles_from_body_and_velocity(c_bv)
    return np.array([radius - RE, longitude, latitude, speed, gamma, chi, alpha, beta, sigma])


def cartesian_initial_state(spherical):
    altitude, longitude, latitude, speed, gamma, chi, alpha, beta, sigma = spherical
    c_ne = ned_from_ecef(latitude, longitude)        # at t = 0 the Earth and inertial axes agree
    radius = RE + altitude
    position = radius * np.array([math.cos(latitude) * math.cos(longitude),
                                  math.cos(latitude) * math.sin(longitude), math.sin(latitude)])
    v_ned = speed * np.array([math.cos(gamma) * math.cos(chi), math.cos(gamma) * math.sin(chi),
                              -math.sin(gamma)])
    velocity = c_ne.T @ v_ned + np.cross([0.0, 0.0, OMEGA], position)
    c_bi = (body_from_velocity_frame(alpha, beta, sigma) @ velocity_frame_from_ned(gamma, chi)
            @ c_ne)
    return np.concatenate((position, velocity, dcm_to_quaternion(c_bi)))


def test_kinematics_agree_with_an_independent_quaternion_integration():
    vehicle = VehicleProperties()
    aero = SimpleAero()
    dynamics = SixDofModel(J0, vehicle, atmosphere=exponential_atmosphere, aerodynamics=aero)
    initial = np.array([40_000.0, 0.1, 0.3, 3000.0, math.radians(-1.0), math.radians(45.0),
                        math.radians(10.0), math.radians(1.0), math.radians(20.0)])
    state = np.zeros(12)
    state[0] = RE + initial[0]
    state[1:9] = initial[1:]
    state[9:12] = prescribed_body_rate(0.0)
    cartesian = cartesian_initial_state(initial)
    np.testing.assert_allclose(spherical_from_cartesian(0.0, cartesian), initial, atol=1e-9)
    step_s = 0.005
    worst = np.zeros(9)
    bank_excursion = 0.0
    for step in range(4000):            # a 20 s manoeuvre
        time_s = step * step_s
        state = rk4_step(lambda t, x: dynamics.derivative(x, torque_for_prescribed_rate(t)),
                         time_s, state, step_s)
        cartesian = rk4_step(lambda t, x: cartesian_derivative(t, x, vehicle, aero), time_s,
                             cartesian, step_s)
        cartesian[6:10] /= np.linalg.norm(cartesian[6:10])
        reference = spherical_from_cartesian(time_s + step_s, cartesian)
        mine = np.concatenate(([state[0] - RE], state[1:9]))
        worst = np.maximum(worst, np.abs(mine - reference))
        bank_excursion = max(bank_excursion, abs(state[8] - initial[8]))
    angles_deg = np.degrees(worst[6:9])
    print('worst discrepancy: altitude %.3g m, speed %.3g m/s, lon/lat/gamma/chi %s deg, '
          'alpha/beta/sigma %s deg' % (worst[0], worst[3], np.degrees(worst[[1, 2, 4, 5]]),
                                       angles_deg))
    assert math.degrees(bank_excursion) > 10.0, 'the bank angle really moved'
    assert worst[0] < 1e-3, f'altitude discrepancy {worst[0]} m'
    assert worst[3] < 1e-6, f'speed discrepancy {worst[3]} m/s'
    assert np.all(np.degrees(worst[[1, 2, 4, 5]]) < 1e-7), np.degrees(worst[[1, 2, 4, 5]])
    assert np.all(angles_deg < 1e-6), f'alpha, beta, sigma discrepancy {angles_deg} deg'


def test_control_oriented_kinematics_are_the_limit_without_translation():
    """With omega_V/I = 0 the full kinematics are exactly R(alpha, beta) omega."""
    from rotational import kinematics_matrix
    alpha, beta = 0.3, -0.2
    inverse = np.array([[0.0, math.sin(alpha), math.cos(alpha) * math.cos(beta)],
                        [1.0, 0.0, math.sin(beta)],
                        [0.0, -math.cos(alpha), math.sin(alpha) * math.cos(beta)]])
    np.testing.assert_allclose(kinematics_matrix(alpha, beta) @ inverse, np.eye(3), atol=1e-14)
    # and the sigma-rotation axis of the body-from-velocity transform is the velocity vector
    c_bv = body_from_velocity_frame(alpha, beta, 0.4)
    np.testing.assert_allclose(c_bv @ np.array([1.0, 0.0, 0.0]),
                               [math.cos(alpha) * math.cos(beta), math.sin(beta),
                                math.sin(alpha) * math.cos(beta)], atol=1e-14)
    np.testing.assert_allclose(rot_x(0.4) @ np.array([1.0, 0.0, 0.0]), [1.0, 0.0, 0.0])
