"""6-DOF reentry vehicle over a spherical, rotating Earth (pure numpy/math).

State vector (SI, 12 elements)::

    [radius_m, longitude_rad, latitude_rad, speed_mps, gamma_rad, chi_rad,
     alpha_rad, beta_rad, sigma_rad, p_radps, q_radps, r_radps]

Translational motion (Earth-relative velocity V, flight-path angle gamma
positive climbing, heading chi from north positive towards east; Vinh 1981,
Lu 2003), with lift L, drag D, side force Y, gravity g = mu / r^2 and Earth
rate Omega::

    r'     = V sin g
    lon'   = V cos g sin chi / (r cos lat)
    lat'   = V cos g cos chi / r
    V'     = -D/m - g sin g + W^2 r cos lat (sin g cos lat - cos g sin lat cos chi)
    V g'   = (L cos s - Y sin s)/m - (g - V^2/r) cos g + 2 W V cos lat sin chi
             + W^2 r cos lat (cos g cos lat + sin g sin lat cos chi)
    V chi' = (L sin s + Y cos s)/(m cos g) + V^2/r cos g sin chi tan lat
             - 2 W V (tan g cos chi cos lat - sin lat)
             + W^2 r sin chi sin lat cos lat / cos g

Positive bank sigma tilts the lift to the right (heading increases).

Attitude kinematics, full (with the trajectory coupling): the body's inertial
rate is omega = omega_B/W + omega_W/V + omega_V/I, which solves to::

    [alpha', beta', sigma'] = R(alpha, beta) (omega - C_BV omega_V/I)

with R the control-oriented matrix of the paper (eq. 3; R^-1 maps
[alpha', beta', sigma'] to body rates) and omega_V/I, expressed in the
velocity frame, = gamma' y + chi' (-sin g, 0, cos g) + C_VN (omega_N/E +
omega_E/I), omega_N/E = (lon' cos lat, -lat', -lon' sin lat) and omega_E/I =
W (cos lat, 0, -sin lat) in NED. Without translational motion omega_V/I = 0
and the kinematics reduce to the paper's control-oriented model.

Rigid body: J omega' = -omega x (J omega) + u_applied + d + M_aero (J with Ixz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rlv_common import reference_vehicle, small_matrix

EARTH_MU_M3PS2 = 3.986004418e14       # WGS-84 gravitational parameter
EARTH_RADIUS_M = 6_371_000.0          # spherical Earth, mean radius
EARTH_RATE_RADPS = 7.2921159e-5       # sidereal rotation rate
STATE_SIZE = 12
RADIUS, LONGITUDE, LATITUDE, SPEED, GAMMA, CHI, ALPHA, BETA, SIGMA, P, Q, R = range(12)
STATE_NAMES = ('radius_m', 'longitude_rad', 'latitude_rad', 'speed_mps', 'gamma_rad',
               'chi_rad', 'alpha_rad', 'beta_rad', 'sigma_rad', 'p_radps', 'q_radps', 'r_radps')


@dataclass
class VehicleProperties:
    """Mass and aerodynamic reference geometry; defaults: ``rlv_common.reference_vehicle``."""
    mass_kg: float = reference_vehicle.MASS_KG
    reference_area_m2: float = reference_vehicle.REFERENCE_AREA_M2
    reference_span_m: float = reference_vehicle.REFERENCE_SPAN_M    # optional aero moments only
    reference_chord_m: float = reference_vehicle.REFERENCE_CHORD_M


@dataclass
class AirData:
    """What the plant publishes on /rlv/air_data and uses for the forces."""

    mach: float
    dynamic_pressure_Pa: float
    density_kgpm3: float
    altitude_m: float


def validate_inertia(inertia_kgm2: np.ndarray, name: str = 'inertia') -> np.ndarray:
    """Return the inertia as a float 3x3 array or raise ValueError with the reason."""
    matrix = np.asarray(inertia_kgm2, dtype=float)
    if matrix.shape != (3, 3):
        raise ValueError(f'{name} must be 3x3, got shape {matrix.shape}')
    if not np.all(np.isfinite(matrix)):
        raise ValueError(f'{name} has non-finite entries')
    if not np.allclose(matrix, matrix.T, rtol=1e-12, atol=1e-9):
        raise ValueError(f'{name} must be symmetric')
    if np.min(np.linalg.eigvalsh(matrix)) <= 0.0:
        raise ValueError(f'{name} must be positive definite')
    return matrix


class SixDofModel:
    """Derivative of the 12-element state; set the flags to simplify the model.

    ``atmosphere(altitude_m)`` must return an object with ``density_kgpm3``
    and ``speed_of_sound_mps``; ``aerodynamics.coefficients(alpha, beta, mach)``
    returns (CL, CD, CY) and ``aerodynamics.moment_coefficients(...)`` the
    optional (Cl, Cm, Cn).
    """

    def __init__(self, inertia_kgm2: np.ndarray, vehicle: VehicleProperties,
                 atmosphere=None, aerodynamics=None, translational: bool = True,
                 earth_rotation: bool = True, aerodynamic_forces: bool = True,
                 aerodynamic_moments: bool = False):
        self.inertia = validate_inertia(inertia_kgm2)
        self.inertia_rows = self.inertia.tolist()
        # Not np.linalg.inv: LAPACK's kernel, and its last bits, depend on the CPU.
        self.inertia_inv_rows = small_matrix.inverse3(self.inertia_rows)
        self.vehicle = vehicle
        self.atmosphere = atmosphere
        self.aerodynamics = aerodynamics
        self.translational = translational
        self.earth_rate = EARTH_RATE_RADPS if earth_rotation else 0.0
        self.aerodynamic_forces = aerodynamic_forces and aerodynamics is not None
        self.aerodynamic_moments = aerodynamic_moments and aerodynamics is not None
        if (self.aerodynamic_forces or self.aerodynamic_moments) and atmosphere is None:
            raise ValueError('aerodynamic forces need an atmosphere model')

    # ------------------------------------------------------------------ pieces
    def air_data(self, state) -> AirData:
        altitude = state[RADIUS] - EARTH_RADIUS_M
        if self.atmosphere is None:
            return AirData(0.0, 0.0, 0.0, altitude)
        air = self.atmosphere(altitude)
        speed = state[SPEED]
        return AirData(speed / air.speed_of_sound_mps, 0.5 * air.density_kgpm3 * speed * speed,
                       air.density_kgpm3, altitude)

    def forces_N(self, state, air: AirData) -> tuple[float, float, float]:
        """Lift, drag, side force (N)."""
        if not self.aerodynamic_forces or air.dynamic_pressure_Pa == 0.0:
            return 0.0, 0.0, 0.0
        cl, cd, cy = self.aerodynamics.coefficients(state[ALPHA], state[BETA], air.mach)
        qs = air.dynamic_pressure_Pa * self.vehicle.reference_area_m2
        return qs * cl, qs * cd, qs * cy

    def aerodynamic_moment_Nm(self, state, air: AirData) -> tuple[float, float, float]:
        if not self.aerodynamic_moments or air.dynamic_pressure_Pa == 0.0:
            return 0.0, 0.0, 0.0
        c_roll, c_pitch, c_yaw = self.aerodynamics.moment_coefficients(
            state[ALPHA], state[BETA], air.mach)
        qs = air.dynamic_pressure_Pa * self.vehicle.reference_area_m2
        span, chord = self.vehicle.reference_span_m, self.vehicle.reference_chord_m
        return qs * span * c_roll, qs * chord * c_pitch, qs * span * c_yaw

    # ------------------------------------------------------------------ total
    def derivative(self, state: np.ndarray, torque_Nm) -> np.ndarray:
        """d state / dt for the total external torque (applied + disturbance), N m.

        Works on a list copy of the state: indexing Python floats is much cheaper
        than indexing numpy scalars, and this runs four times per RK4 sub-step.
        """
        x = state.tolist()
        tx, ty, tz = torque_Nm.tolist() if isinstance(torque_Nm, np.ndarray) else torque_Nm
        moment = (0.0, 0.0, 0.0)
        if self.translational or self.aerodynamic_moments:
            air = self.air_data(x)
            moment = self.aerodynamic_moment_Nm(x, air)
        if self.translational:
            lift, drag, side = self.forces_N(x, air)
            rates = translational_rates(x[0], x[2], x[3], x[4], x[5], x[SIGMA], lift, drag,
                                        side, self.vehicle.mass_kg, self.earth_rate)
        else:
            rates = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return np.array(rates + rotational_rates(
            x, rates, self.translational, self.earth_rate, tx + moment[0], ty + moment[1],
            tz + moment[2], self.inertia_rows, self.inertia_inv_rows))


# Scalar pieces of the derivative, module functions so that rlv_plant.kernel
# compiles these very lines: one set of equations for both paths.
def translational_rates(radius, lat, speed, gamma, chi, sigma, lift, drag, side, mass, w):
    """(r', lon', lat', V', gamma', chi') per the module docstring; w the Earth rate."""
    g = EARTH_MU_M3PS2 / (radius * radius)
    sg, cg = math.sin(gamma), math.cos(gamma)
    sc, cc = math.sin(chi), math.cos(chi)
    sl, cl = math.sin(lat), math.cos(lat)
    ss, cs = math.sin(sigma), math.cos(sigma)
    radius_dot = speed * sg
    longitude_dot = speed * cg * sc / (radius * cl)
    latitude_dot = speed * cg * cc / radius
    speed_dot = (-drag / mass - g * sg
                 + w * w * radius * cl * (sg * cl - cg * sl * cc))
    gamma_dot = ((lift * cs - side * ss) / mass - (g - speed * speed / radius) * cg
                 + 2.0 * w * speed * cl * sc
                 + w * w * radius * cl * (cg * cl + sg * sl * cc)) / speed
    chi_dot = ((lift * ss + side * cs) / (mass * cg)
               + speed * speed / radius * cg * sc * sl / cl
               - 2.0 * w * speed * (sg / cg * cc * cl - sl)
               + w * w * radius * sc * sl * cl / cg) / speed
    return radius_dot, longitude_dot, latitude_dot, speed_dot, gamma_dot, chi_dot


def velocity_frame_rate(lat, gamma, chi, longitude_dot, latitude_dot, gamma_dot, chi_dot, w):
    """omega_V/I expressed in the velocity frame (rad/s).

    Scalar form of gamma' y + chi' (-sin g, 0, cos g) + Ry(gamma) Rz(chi) w_NED:
    on 3-vectors plain floats are several times faster than numpy here.
    """
    sl, cl = math.sin(lat), math.cos(lat)
    sg, cg = math.sin(gamma), math.cos(gamma)
    sc, cc = math.sin(chi), math.cos(chi)
    rotation = longitude_dot + w
    n1, n2, n3 = rotation * cl, -latitude_dot, -rotation * sl
    m1, m2 = cc * n1 + sc * n2, -sc * n1 + cc * n2          # Rz(chi)
    return (-chi_dot * sg + cg * m1 - sg * n3,               # Ry(gamma)
            gamma_dot + m2,
            chi_dot * cg + sg * m1 + cg * n3)


def body_from_velocity(alpha, beta, sigma, w1, w2, w3):
    """C_BV vector = Ry(alpha) Rz(-beta) Rx(sigma) vector, in scalars."""
    ss, cs = math.sin(sigma), math.cos(sigma)
    sb, cb = math.sin(beta), math.cos(beta)
    sa, ca = math.sin(alpha), math.cos(alpha)
    a2, a3 = cs * w2 + ss * w3, -ss * w2 + cs * w3             # Rx(sigma)
    b1, b2 = cb * w1 - sb * a2, sb * w1 + cb * a2               # Rz(-beta)
    return ca * b1 - sa * a3, b2, sa * b1 + ca * a3             # Ry(alpha)


def rotational_rates(x, rates, translational, w, mx_ext, my_ext, mz_ext, inertia, inertia_inv):
    """(alpha', beta', sigma', p', q', r') for the total external moment (N m)."""
    alpha, beta, sigma, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    sa, ca = math.sin(alpha), math.cos(alpha)
    tb, secb = math.tan(beta), 1.0 / math.cos(beta)
    relative_p, relative_q, relative_r = p, q, r
    if translational:
        v1, v2, v3 = velocity_frame_rate(x[2], x[4], x[5], rates[1], rates[2], rates[4],
                                         rates[5], w)
        c1, c2, c3 = body_from_velocity(alpha, beta, sigma, v1, v2, v3)
        relative_p, relative_q, relative_r = p - c1, q - c2, r - c3
    (j11, j12, j13), (j21, j22, j23), (j31, j32, j33) = inertia
    (i11, i12, i13), (i21, i22, i23), (i31, i32, i33) = inertia_inv
    hx = j11 * p + j12 * q + j13 * r
    hy = j21 * p + j22 * q + j23 * r
    hz = j31 * p + j32 * q + j33 * r
    mx = mx_ext - (q * hz - r * hy)
    my = my_ext - (r * hx - p * hz)
    mz = mz_ext - (p * hy - q * hx)
    # [alpha', beta', sigma'] = R(alpha, beta) (omega - C_BV omega_V/I)
    return (-ca * tb * relative_p + relative_q - sa * tb * relative_r,
            sa * relative_p - ca * relative_r,
            secb * (ca * relative_p + sa * relative_r),
            i11 * mx + i12 * my + i13 * mz,
            i21 * mx + i22 * my + i23 * mz,
            i31 * mx + i32 * my + i33 * mz)
