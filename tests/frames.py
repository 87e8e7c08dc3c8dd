"""Reference frames and elementary rotations of the 6-DOF plant (no ROS).

Frames (all right-handed):
- N  local North-East-Down at the vehicle's position;
- V  velocity (trajectory) frame: x along the Earth-relative velocity,
     from N by heading chi about z (from north, positive towards east) then
     flight-path angle gamma about y (positive climbing): C_VN = Ry(gamma) Rz(chi);
- W  wind frame: V rolled by the bank angle sigma about x (positive: right
     wing down, lift tilts to the right): C_WV = Rx(sigma);
- B  body frame FRD: C_BW = Ry(alpha) Rz(-beta), so the velocity in B is
     V (cos a cos b, sin b, sin a cos b) (alpha > 0 nose up, beta > 0 wind from
     the right).
``R?(angle)`` are *frame* rotations (passive), C_XY maps Y components to X.
"""

from __future__ import annotations

import math

import numpy as np


def rot_x(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def rot_y(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def rot_z(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def body_from_velocity_frame(alpha_rad: float, beta_rad: float, sigma_rad: float) -> np.ndarray:
    """C_BV = Ry(alpha) Rz(-beta) Rx(sigma)."""
    return rot_y(alpha_rad) @ rot_z(-beta_rad) @ rot_x(sigma_rad)


def velocity_frame_from_ned(gamma_rad: float, chi_rad: float) -> np.ndarray:
    """C_VN = Ry(gamma) Rz(chi)."""
    return rot_y(gamma_rad) @ rot_z(chi_rad)


def ned_from_ecef(latitude_rad: float, longitude_rad: float) -> np.ndarray:
    """C_NE for a spherical Earth (E: x to lat 0 / lon 0, z to the north pole)."""
    sl, cl = math.sin(latitude_rad), math.cos(latitude_rad)
    so, co = math.sin(longitude_rad), math.cos(longitude_rad)
    return np.array([[-sl * co, -sl * so, cl],
                     [-so, co, 0.0],
                     [-cl * co, -cl * so, -sl]])


def aerodynamic_angles_from_body_and_velocity(c_bv: np.ndarray) -> tuple[float, float, float]:
    """Invert C_BV = Ry(a) Rz(-b) Rx(s) for (alpha, beta, sigma) in rad.

    Column 0 of C_BV is the velocity direction in body axes:
    (cos a cos b, sin b, sin a cos b); row 1 carries the bank angle:
    C_BV[1] = (sin b, cos b cos s, cos b sin s).
    """
    beta = math.asin(max(-1.0, min(1.0, c_bv[1, 0])))
    alpha = math.atan2(c_bv[2, 0], c_bv[0, 0])
    sigma = math.atan2(c_bv[1, 2], c_bv[1, 1])
    return alpha, beta, sigma


def quaternion_to_dcm(quaternion: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternion of a frame rotation -> C (maps old to new axes)."""
    w, x, y, z = quaternion / np.linalg.norm(quaternion)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)],
        [2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)],
        [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)],
    ])


def dcm_to_quaternion(dcm: np.ndarray) -> np.ndarray:
    """Inverse of ``quaternion_to_dcm`` (scalar-first, w >= 0)."""
    trace = np.trace(dcm)
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = np.array([0.25 * s, (dcm[1, 2] - dcm[2, 1]) / s, (dcm[2, 0] - dcm[0, 2]) / s,
                      (dcm[0, 1] - dcm[1, 0]) / s])
    else:
        i = int(np.argmax(np.diag(dcm)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + dcm[i, i] - dcm[j, j] - dcm[k, k])
        q = np.zeros(4)
        q[0] = (dcm[j, k] - dcm[k, j]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (dcm[i, j] + dcm[j, i]) / s
        q[1 + k] = (dcm[i, k] + dcm[k, i]) / s
    return q if q[0] >= 0 else -q


def quaternion_rate(quaternion: np.ndarray, omega_new_frame: np.ndarray) -> np.ndarray:
    """d/dt of the frame quaternion for the angular velocity of the new frame
    relative to the old one, expressed in the new frame."""
    w, x, y, z = quaternion
    p, q, r = omega_new_frame
    return 0.5 * np.array([-x * p - y * q - z * r,
                           w * p + y * r - z * q,
                           w * q + z * p - x * r,
                           w * r + x * q - y * p])
