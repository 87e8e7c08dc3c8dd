"""The industry baselines' step (NDI with a PI outer loop, incremental NDI) in scalar arithmetic.

The same rules as ``law_kernel`` (floats and flat sequences, IEEE operations and libm only,
a fixed order; ``law_kernel_numba`` compiles this module with it, bit-identical): the sample
``x`` and the outputs ``out`` have ``law_kernel``'s layout, the command and rate filters
``law_kernel``'s state slots and transitions (its ``command_rate``, ``filter_rate_command``);
the rest of the state and of the parameters is laid out here. The equations are
``ndi.py``'s docstring.
"""

from __future__ import annotations

import math

from rlv_controller.laws.law_kernel import (
    FILTER_SIZE,
    OUT_COMMAND_RATE,
    OUT_ESTIMATES,
    OUT_RATE_COMMAND,
    OUT_RATE_ERROR,
    OUT_S1,
    OUT_S2,
    OUT_SATURATION,
    OUT_TORQUE,
    P_J0,
    P_PERIOD,
    ST_COMMAND_X1,
    ST_COMMAND_X2,
    ST_RATE_X1,
    ST_RATE_X2,
    ST_STARTED,
    X_ATTITUDE,
    X_COMMAND,
    X_RATE,
    command_rate,
    filter_axis,
    filter_rate_command,
    gyroscopic,
    matrix_times,
)

# ---- state after law_kernel's filter slots (1..12)
NDI_ST_INTEGRAL = 13            # integral of e1 per attitude channel (rad s)
NDI_ST_RATE_X1, NDI_ST_RATE_X2 = 16, 19          # INDI: filter on the measured rate
NDI_ST_TORQUE_X1, NDI_ST_TORQUE_X2 = 22, 25      # INDI: the same filter on u0
NDI_ST_ACTUATOR = 28            # INDI: the nominal actuator model's output (N m)
NDI_ST_LAST_COMMAND = 31        # INDI: the law's previous torque command (N m)
NDI_STATE_SIZE = 34

# ---- p after J0 (0..8) and the period (9)
NDI_P_KP, NDI_P_KI, NDI_P_RATE_GAIN = 10, 13, 16   # 3 each: 1/s, 1/s^2, 1/s
NDI_P_TORQUE_LIMIT = 19         # the law's knowledge of u_max (N m)
NDI_P_CONDITIONAL = 20          # 1.0: the integral held while the command saturates
NDI_P_RATE_LIMIT_ON, NDI_P_RATE_LIMIT = 21, 22     # limit of the corrective rate (3, rad/s)
NDI_P_ACTUATOR_POLE = 25        # INDI: exp(-2 pi f T) of the nominal actuator (0: ideal)
NDI_PARAMETER_SIZE = 26

# ---- phi: command filter, rate filter (law_kernel's), then INDI's measurement filter
MEASUREMENT_FILTER = 2 * FILTER_SIZE
NDI_TRANSITION_SIZE = 3 * FILTER_SIZE


def ndi_start(state, x):
    """First sample after a reset: the command filter at rest at the command, the rate
    filter at rest at the measured rate, the integral at zero; INDI's measurement filter
    at rest at the measured rate and its torque filter, actuator model and command at 0."""
    for axis in range(3):
        state[ST_COMMAND_X1 + axis] = x[X_COMMAND + axis]
        state[ST_COMMAND_X2 + axis] = 0.0
        state[ST_RATE_X1 + axis] = x[X_RATE + axis]
        state[ST_RATE_X2 + axis] = 0.0
        state[NDI_ST_INTEGRAL + axis] = 0.0
        state[NDI_ST_RATE_X1 + axis] = x[X_RATE + axis]
        state[NDI_ST_RATE_X2 + axis] = 0.0
        state[NDI_ST_TORQUE_X1 + axis] = 0.0
        state[NDI_ST_TORQUE_X2 + axis] = 0.0
        state[NDI_ST_ACTUATOR + axis] = 0.0
        state[NDI_ST_LAST_COMMAND + axis] = 0.0
    state[ST_STARTED] = 1.0


def pi_rate_command(state, p, phi, x, out):
    """The PI outer loop through the kinematics: omega_c = R^-1 Omega_c' - limited(R^-1 (kp e1
    + ki integral e1)); the rate filter's period means (x1, x2); returns (means, clipped)."""
    command_rate(state, p, phi, x, out)
    corrective_rate = [0.0] * 3       # kp e1 + ki integral, per attitude channel (rad/s)
    for axis in range(3):
        e1 = x[X_ATTITUDE + axis] - x[X_COMMAND + axis]
        out[OUT_S1 + axis] = e1
        corrective_rate[axis] = (p[NDI_P_KP + axis] * e1
                                 + p[NDI_P_KI + axis] * state[NDI_ST_INTEGRAL + axis])
    sa, ca = math.sin(x[X_ATTITUDE]), math.cos(x[X_ATTITUDE])
    sb, cb = math.sin(x[X_ATTITUDE + 1]), math.cos(x[X_ATTITUDE + 1])
    # R^-1 = [[0, sa, ca cb], [1, 0, sb], [0, -ca, sa cb]] (base.kinematics_matrix_inverse)
    rates = (out[OUT_COMMAND_RATE], out[OUT_COMMAND_RATE + 1], out[OUT_COMMAND_RATE + 2])
    feedforward = (sa * rates[1] + ca * cb * rates[2], rates[0] + sb * rates[2],
                   -ca * rates[1] + sa * cb * rates[2])
    c = corrective_rate
    corrective = (sa * c[1] + ca * cb * c[2], c[0] + sb * c[2], -ca * c[1] + sa * cb * c[2])
    clipped = False
    for axis in range(3):
        feedback = corrective[axis]
        if p[NDI_P_RATE_LIMIT_ON] != 0.0:
            # Only the corrective part is limited: the guidance feedforward passes.
            limit = p[NDI_P_RATE_LIMIT + axis]
            if abs(feedback) > limit:
                clipped = True
                feedback = limit if feedback > 0.0 else -limit
        out[OUT_RATE_COMMAND + axis] = feedforward[axis] - feedback
    return filter_rate_command(state, p, phi, out), clipped


def rate_pseudo_control(p, x, means, out, axis):
    """nu = x2 - k_omega e2, e2 = omega - x1: the rate loop's demanded angular acceleration."""
    e2 = x[X_RATE + axis] - means[axis]
    out[OUT_S2 + axis] = e2
    out[OUT_RATE_ERROR + axis] = e2
    return means[3 + axis] - p[NDI_P_RATE_GAIN + axis] * e2


def pi_finish(state, p, x, out, clipped):
    """Saturation degree of the law's own command, then the integral's Euler step, held
    (every channel: the kinematics couple them) while the command saturates or the corrective
    rate is clipped (conditional integration)."""
    u_max = p[NDI_P_TORQUE_LIMIT]
    saturated = False
    for axis in range(3):
        torque = out[OUT_TORQUE + axis]
        theta = 1.0
        if abs(torque) > u_max:
            theta = u_max / abs(torque)
            saturated = True
        out[OUT_SATURATION + axis] = theta
    held = clipped or (saturated and p[NDI_P_CONDITIONAL] != 0.0)
    period = p[P_PERIOD]
    for axis in range(3):
        if not held:
            state[NDI_ST_INTEGRAL + axis] = state[NDI_ST_INTEGRAL + axis] + period * out[
                OUT_S1 + axis]
        out[OUT_ESTIMATES + axis] = state[NDI_ST_INTEGRAL + axis]


def ndi_pi_step(state, p, phi, x, out):
    """One NDI-PI period (ndi.py): u = omega x J0 omega + J0 nu."""
    if state[ST_STARTED] == 0.0:
        ndi_start(state, x)
    means, clipped = pi_rate_command(state, p, phi, x, out)
    nu = [0.0] * 3
    for axis in range(3):
        nu[axis] = rate_pseudo_control(p, x, means, out, axis)
    for axis in range(3):
        out[OUT_TORQUE + axis] = gyroscopic(p, x, axis) + matrix_times(
            p, P_J0, nu[0], nu[1], nu[2], axis)
    pi_finish(state, p, x, out, clipped)


def indi_step(state, p, phi, x, out):
    """One INDI period (ndi.py): u = u0_f + J0 (nu - omega'_f)."""
    if state[ST_STARTED] == 0.0:
        ndi_start(state, x)
    period = p[P_PERIOD]
    pole = p[NDI_P_ACTUATOR_POLE]
    u_max = p[NDI_P_TORQUE_LIMIT]
    believed = [0.0] * 3      # u0_f: the believed torque through the measurement filter
    rate_derivative = [0.0] * 3   # omega'_f
    for axis in range(3):
        # What the law believes acted over the last period: its command through the nominal
        # actuator and its knowledge of the limit (not the applied torque: it is not given).
        actuator = pole * state[NDI_ST_ACTUATOR + axis] + (1.0 - pole) * state[
            NDI_ST_LAST_COMMAND + axis]
        state[NDI_ST_ACTUATOR + axis] = actuator
        if actuator > u_max:
            actuator = u_max
        elif actuator < -u_max:
            actuator = -u_max
        at = MEASUREMENT_FILTER + 9 * axis
        x1, x2, _, x2_mean = filter_axis(phi, at, state[NDI_ST_RATE_X1 + axis],
                                         state[NDI_ST_RATE_X2 + axis], x[X_RATE + axis], period)
        state[NDI_ST_RATE_X1 + axis] = x1
        state[NDI_ST_RATE_X2 + axis] = x2
        rate_derivative[axis] = x2_mean
        x1, x2, x1_mean, _ = filter_axis(phi, at, state[NDI_ST_TORQUE_X1 + axis],
                                         state[NDI_ST_TORQUE_X2 + axis], actuator, period)
        state[NDI_ST_TORQUE_X1 + axis] = x1
        state[NDI_ST_TORQUE_X2 + axis] = x2
        believed[axis] = x1_mean
    means, clipped = pi_rate_command(state, p, phi, x, out)
    increment = [0.0] * 3     # nu - omega'_f
    for axis in range(3):
        increment[axis] = rate_pseudo_control(p, x, means, out, axis) - rate_derivative[axis]
    for axis in range(3):
        torque = believed[axis] + matrix_times(p, P_J0, increment[0], increment[1],
                                               increment[2], axis)
        out[OUT_TORQUE + axis] = torque
        state[NDI_ST_LAST_COMMAND + axis] = torque
    pi_finish(state, p, x, out, clipped)


KERNEL_STEPS = ('ndi_pi_step', 'indi_step')
