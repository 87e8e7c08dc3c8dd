"""The numba side of ``rlv_plant.kernel`` (imported by ``kernel.load`` only).

Module-level functions so numba's disk cache can serve them (closures would
be compiled again by every process).
"""

from __future__ import annotations

import math
import types

import numba
import numpy as np

from rlv_plant import atmosphere as standard_atmosphere
from rlv_plant import six_dof

jit = numba.njit(cache=True, error_model='numpy')


def _rebind(function, names: dict):
    """``function`` with some globals replaced (its callees' compiled versions)."""
    scope = dict(function.__globals__, **names)
    return types.FunctionType(function.__code__, scope, function.__name__,
                              function.__defaults__, function.__closure__)


translational_rates = jit(six_dof.translational_rates)
# rotational_rates calls the two frame helpers by their module names:
# compile it against their compiled versions.
rotational_rates = jit(_rebind(six_dof.rotational_rates, {
    'velocity_frame_rate': jit(six_dof.velocity_frame_rate),
    'body_from_velocity': jit(six_dof.body_from_velocity)}))

DEGREES_PER_RAD = 180.0 / math.pi           # what math.degrees multiplies by
EARTH_RADIUS_M = six_dof.EARTH_RADIUS_M
MIN_ALTITUDE_M = standard_atmosphere.MIN_ALTITUDE_M


@jit
def locate(breakpoints, value):
    """bisect_right - 1 on the table, or -1 when outside (the Python path clamps)."""
    last = breakpoints.shape[0] - 1
    if not (breakpoints[0] <= value <= breakpoints[last]):
        return -1, 0.0
    low, high = 0, last + 1
    while low < high:
        middle = (low + high) // 2
        if value < breakpoints[middle]:
            high = middle
        else:
            low = middle + 1
    index = min(low - 1, last - 1)
    return index, (value - breakpoints[index]) / (breakpoints[index + 1] - breakpoints[index])


@jit
def bilinear(values, row, row_fraction, column, column_fraction):
    lower = values[row, column] + column_fraction * (values[row, column + 1]
                                                     - values[row, column])
    upper = values[row + 1, column] + column_fraction * (values[row + 1, column + 1]
                                                         - values[row + 1, column])
    return lower + row_fraction * (upper - lower)


@jit
def air(altitude, atmo):
    """(density, speed of sound) or (nan, nan) outside the lower atmosphere."""
    (layer_base, layer_lapse, layer_t, layer_p, layer_exponent, r0,
     hydrostatic, gas, gamma, top) = atmo
    if not (MIN_ALTITUDE_M <= altitude < top):
        return math.nan, math.nan
    geopotential = r0 * altitude / (r0 + altitude)
    layer = 0
    for index in range(1, layer_base.shape[0]):
        if geopotential >= layer_base[index]:
            layer = index
    above = geopotential - layer_base[layer]
    base_t = layer_t[layer]
    if layer_lapse[layer] == 0.0:
        molecular_t = base_t
        pressure = layer_p[layer] * math.exp(-hydrostatic * above / base_t)
    else:
        molecular_t = base_t + layer_lapse[layer] * above
        pressure = layer_p[layer] * (base_t / molecular_t) ** layer_exponent[layer]
    return pressure / (gas * molecular_t), math.sqrt(gamma * gas * molecular_t)


@jit
def derivative(x, tx, ty, tz, vehicle, inertia, inertia_inv, w, atmo, aero):
    """six_dof.SixDofModel.derivative for its kernel configuration; ok flag first."""
    mass, area = vehicle
    alpha_bp, mach_bp, beta_bp, lift_table, drag_table, side_table, scales = aero
    out = np.empty(12)
    density, sound = air(x[0] - EARTH_RADIUS_M, atmo)
    if not math.isfinite(density):
        return False, out
    speed = x[3]
    mach = speed / sound
    qbar = 0.5 * density * speed * speed
    lift = drag = side = 0.0
    if qbar != 0.0:
        row, row_fraction = locate(alpha_bp, x[6] * DEGREES_PER_RAD)
        column, column_fraction = locate(mach_bp, mach)
        index, fraction = locate(beta_bp, x[7] * DEGREES_PER_RAD)
        if row < 0 or column < 0 or index < 0:
            return False, out
        qs = qbar * area
        # As ScaledAerodynamics: each coefficient times its scale (1.0 when unscaled).
        lift = qs * (bilinear(lift_table, row, row_fraction, column, column_fraction)
                     * scales[0])
        drag = qs * (bilinear(drag_table, row, row_fraction, column, column_fraction)
                     * scales[1])
        side = qs * ((side_table[index] + fraction * (side_table[index + 1]
                                                      - side_table[index])) * scales[2])
    rates = translational_rates(x[0], x[2], x[3], x[4], x[5], x[8], lift, drag, side,
                                mass, w)
    rotation = rotational_rates(x, rates, True, w, tx, ty, tz, inertia, inertia_inv)
    for index in range(6):
        out[index] = rates[index]
        out[6 + index] = rotation[index]
    return True, out


@jit
def rk4(state, torque, substeps, step_s, vehicle, inertia, inertia_inv, w, atmo, aero):
    """``substeps`` RK4 steps; torque[i] = the total torque at the i-th derivative call."""
    half = 0.5 * step_s
    x = state.copy()
    for sub in range(substeps):
        ok1, k1 = derivative(x, torque[sub, 0, 0], torque[sub, 0, 1], torque[sub, 0, 2],
                             vehicle, inertia, inertia_inv, w, atmo, aero)
        ok2, k2 = derivative(x + half * k1, torque[sub, 1, 0], torque[sub, 1, 1],
                             torque[sub, 1, 2], vehicle, inertia, inertia_inv, w, atmo, aero)
        ok3, k3 = derivative(x + half * k2, torque[sub, 1, 0], torque[sub, 1, 1],
                             torque[sub, 1, 2], vehicle, inertia, inertia_inv, w, atmo, aero)
        ok4, k4 = derivative(x + step_s * k3, torque[sub, 2, 0], torque[sub, 2, 1],
                             torque[sub, 2, 2], vehicle, inertia, inertia_inv, w, atmo, aero)
        if not (ok1 and ok2 and ok3 and ok4):
            return False, x
        x = x + (step_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    for index in range(12):
        if not math.isfinite(x[index]):
            return False, x
    return True, x
