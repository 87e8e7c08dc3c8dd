"""The laws' step in scalar arithmetic: one source for the pure-Python and the compiled path.

Every function here takes floats and flat float sequences (a list in Python, a float64
array once compiled by ``law_kernel_numba``) and uses only IEEE operations and the C
math library (``math.sqrt``, ``math.pow``, ``math.sin``, ``math.cos``, ``math.exp``), in a
fixed order. numba compiles the same operations to the same machine operations and the
same libm calls (no fast-math, no contraction), so both paths give the same bits
(``tests/unit/test_law_kernel.py``). numpy is avoided on purpose: its vectorised ``power``
and ``einsum`` round differently from the scalar libm path (docs/design.md section 6).

Layouts (offsets into the flat sequences):
- ``state``: the law's internal state, ``STATE_SIZE`` values, set by the law classes;
- ``p``: the validated gains and the constants derived from them, ``PARAMETER_SIZE``;
- ``phi``: each second-order filter's exact one-period transition, per axis the rows
  (x1, x2, integral of x1) times the columns (x1, x2, input), command filter then rate
  filter (``FILTER_SIZE`` each);
- ``x``: the sample, attitude (rad), body rate (rad/s), command (rad);
- ``out``: torque (N m) then the diagnostics of ``OUTPUTS``, three values each.

The equations are the laws' docstrings' (``abftsmc``, ``cabftsmc``, ``bosmc``).
"""

from __future__ import annotations

import math

# ---- out: torque, then the diagnostics in this order, three values each
OUTPUTS = ('torque', 's1', 's2', 'rate_command', 'filtered_rate_command', 'rate_error',
           'command_rate', 'adaptive_estimates', 'saturation_degree')
OUTPUT_SIZE = 3 * len(OUTPUTS)
OUT_TORQUE, OUT_S1, OUT_S2, OUT_RATE_COMMAND, OUT_FILTERED, OUT_RATE_ERROR = 0, 3, 6, 9, 12, 15
OUT_COMMAND_RATE, OUT_ESTIMATES, OUT_SATURATION = 18, 21, 24

# ---- x: the sample
X_ATTITUDE, X_RATE, X_COMMAND = 0, 3, 6

# ---- state
ST_STARTED = 0          # 0 until the first sample has initialised the filters
ST_COMMAND_X1, ST_COMMAND_X2 = 1, 4          # command filter
ST_RATE_X1, ST_RATE_X2 = 7, 10               # filter on omega_c
ST_E1_Z0, ST_E1_Z1 = 13, 16                  # e1 differentiator
ST_OMEGA_N = 19
ST_RHO1 = 22
ST_CLIPPED = 23          # 1.0 on an axis whose corrective rate command was limited
ST_E2_Z0, ST_E2_Z1 = 26, 29                  # e2 differentiator (ABFTSMC)
ST_U_N = 32                                  # ABFTSMC
ST_RHO2 = 35                                 # rho2_hat (ABFTSMC) or rho3_hat (CABFTSMC)
ST_BETA = 36                                 # CABFTSMC
STATE_SIZE = 37

# ---- p: shared by ABFTSMC and CABFTSMC (the attitude loop); J0 and the period first
P_J0 = 0                 # 9, row-major (kg m^2)
P_PERIOD = 9             # control period T (s)
P_LAMBDA11, P_LAMBDA12, P_A1, P_K1 = 10, 13, 16, 17
P_PHI1, P_GAMMA1, P_DELTA1 = 20, 21, 22
P_E1_LIPSCHITZ, P_E1_WIDTH = 23, 24
P_LEVANT_LAMBDA0, P_LEVANT_LAMBDA1, P_LEVANT_SUBSTEPS, P_LEVANT_H = 25, 26, 27, 28
P_RATE_LIMIT_ON, P_RATE_LIMIT = 29, 30       # limit: 3
P_CONDITIONAL, P_TORQUE_LIMIT = 33, 34
# the rate loop
P_LAMBDA21, P_LAMBDA22, P_A2 = 35, 38, 41
P_K2 = 42                # ABFTSMC k2 or CABFTSMC k3 (3)
P_PHI2 = 45              # ABFTSMC phi2 or CABFTSMC epsilon
P_GAMMA2, P_DELTA2 = 46, 47                  # ABFTSMC gamma2, delta2 / CABFTSMC gamma3, delta3
P_E2_LIPSCHITZ, P_E2_WIDTH = 48, 49          # ABFTSMC
P_GAMMA4, P_DELTA4 = 48, 49                  # CABFTSMC (same places: one law each)
P_BETA_BOUND_ON, P_BETA_MAX, P_LEAKAGE = 50, 51, 52
P_LEVANT_CONTINUATION = 53   # 1.0: the Levant differentiators' linear continuation (ours)
P_BETA_GATED = 54            # 1.0: beta_hat rises only while some theta_i < 1 (ours)
# BOSMC: its own gains after J0 and the period
P_C1, P_ETA1, P_C2, P_ETA2 = 10, 13, 16, 19
# 1.0: the rate error is e2 = omega - x1 (the filter's output; ours); 0.0: e2 = omega -
# omega_c (seed eq. 11: the filter only gives omega_c', Remark 4).
P_E2_FROM_FILTER = 55
P_LAYER_PER_AXIS = 56        # 1.0: CABFTSMC's layer e2_i/(|e2_i| + eps) (ours); 0.0: the
                             # vector form e2/(||e2|| + eps) of Remark 9
PARAMETER_SIZE = 57

FILTER_SIZE = 27         # 3 axes x 3 rows x 3 columns
COMMAND_FILTER, RATE_FILTER = 0, FILTER_SIZE


def sign(value):
    """numpy's sign: -1, 0 or 1; a NaN stays NaN."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return value


def unit_clip(value):
    """Clip to [-1, 1]; a NaN stays NaN."""
    if value > 1.0:
        return 1.0
    if value < -1.0:
        return -1.0
    return value


def sig(value, exponent):
    """sig(x)^a = |x|^a sign(x)."""
    return math.pow(abs(value), exponent) * sign(value)


def boundary_sign(value, width):
    """sign(s) outside the layer |s| <= width, s / width inside (width 0: sign)."""
    if width <= 0.0:
        return sign(value)
    return unit_clip(value / width)


def norm3(v, at):
    """Euclidean norm of v[at:at + 3]."""
    return math.sqrt(v[at] * v[at] + v[at + 1] * v[at + 1] + v[at + 2] * v[at + 2])


def dead_zone_step(estimate, norm, dead_zone, rate, period_s, frozen):
    """One Euler step of the dead-zone adaptive law (seed eq. 56) on |s| = ``norm``."""
    if norm > dead_zone and not frozen:
        return estimate + period_s * rate * norm
    return estimate


def filter_axis(phi, at, x1, x2, held_input, period_s):
    """One period of a second-order filter on one axis: (x1, x2, mean x1, mean x2)."""
    new_x1 = phi[at] * x1 + phi[at + 1] * x2 + phi[at + 2] * held_input
    new_x2 = phi[at + 3] * x1 + phi[at + 4] * x2 + phi[at + 5] * held_input
    integral = phi[at + 6] * x1 + phi[at + 7] * x2 + phi[at + 8] * held_input
    return new_x1, new_x2, integral / period_s, (new_x1 - x1) / period_s


def levant_axis(z0, z1, signal, lipschitz, width, lambda0, lambda1, substeps, h,
                continuation):
    """One period of the Levant differentiator on one axis with ``signal`` held: (z0, z1).
    ``continuation``: |e|^(1/2) held at width^(1/2) inside the layer (ours; the seed's
    eq. 54 keeps |e|^(1/2) there)."""
    root = math.sqrt(lipschitz)
    for _ in range(substeps):
        error = z0 - signal
        layer = unit_clip(error / width)
        magnitude = abs(error)
        if continuation and magnitude < width:
            magnitude = width            # linear continuation inside the layer
        z0, z1 = (z0 + h * (-lambda0 * root * math.sqrt(magnitude) * layer + z1),
                  z1 + h * (-lambda1 * lipschitz * layer))
    return z0, z1


def matrix_times(m, at, v0, v1, v2, row):
    """Row ``row`` of the row-major 3x3 m[at:at + 9] times (v0, v1, v2)."""
    base = at + 3 * row
    return m[base] * v0 + m[base + 1] * v1 + m[base + 2] * v2


def start_filters(state, x):
    """First sample after a reset: command filter at rest at the command, rate filter at
    rest at the measured rate, e1 differentiator at e1 with zero derivative."""
    for axis in range(3):
        state[ST_COMMAND_X1 + axis] = x[X_COMMAND + axis]
        state[ST_COMMAND_X2 + axis] = 0.0
        state[ST_RATE_X1 + axis] = x[X_RATE + axis]
        state[ST_RATE_X2 + axis] = 0.0
        state[ST_E1_Z0 + axis] = x[X_ATTITUDE + axis] - x[X_COMMAND + axis]
        state[ST_E1_Z1 + axis] = 0.0
    state[ST_STARTED] = 1.0


def command_rate(state, p, phi, x, out):
    """The command filter's period mean Omega_c' into out[OUT_COMMAND_RATE]."""
    period = p[P_PERIOD]
    for axis in range(3):
        x1, x2, _, x2_mean = filter_axis(
            phi, COMMAND_FILTER + 9 * axis, state[ST_COMMAND_X1 + axis],
            state[ST_COMMAND_X2 + axis], x[X_COMMAND + axis], period)
        state[ST_COMMAND_X1 + axis] = x1
        state[ST_COMMAND_X2 + axis] = x2
        out[OUT_COMMAND_RATE + axis] = x2_mean


def filter_rate_command(state, p, phi, out):
    """The filter on omega_c (out[OUT_RATE_COMMAND]): its period means x1, x2, returned."""
    period = p[P_PERIOD]
    means = [0.0] * 6
    for axis in range(3):
        x1, x2, x1_mean, x2_mean = filter_axis(
            phi, RATE_FILTER + 9 * axis, state[ST_RATE_X1 + axis], state[ST_RATE_X2 + axis],
            out[OUT_RATE_COMMAND + axis], period)
        state[ST_RATE_X1 + axis] = x1
        state[ST_RATE_X2 + axis] = x2
        means[axis] = x1_mean
        means[3 + axis] = x2_mean
        out[OUT_FILTERED + axis] = x1_mean
    return means


def ftsmc_rate_command(state, p, phi, x, out):
    """ABFTSMC/CABFTSMC attitude loop: s1 and omega_c = R^-1 Omega_c' + limited
    (omega_n - R^-1 (lambda11 e1 + lambda12 sig(e1)^a1)); the filter's x1, x2."""
    command_rate(state, p, phi, x, out)
    terminal = [0.0] * 3
    for axis in range(3):
        e1 = x[X_ATTITUDE + axis] - x[X_COMMAND + axis]
        z0, z1 = levant_axis(state[ST_E1_Z0 + axis], state[ST_E1_Z1 + axis], e1,
                             p[P_E1_LIPSCHITZ], p[P_E1_WIDTH], p[P_LEVANT_LAMBDA0],
                             p[P_LEVANT_LAMBDA1], int(p[P_LEVANT_SUBSTEPS]), p[P_LEVANT_H],
                             p[P_LEVANT_CONTINUATION] != 0.0)
        state[ST_E1_Z0 + axis] = z0
        state[ST_E1_Z1 + axis] = z1
        terminal[axis] = p[P_LAMBDA11 + axis] * e1 + p[P_LAMBDA12 + axis] * sig(e1, p[P_A1])
        out[OUT_S1 + axis] = z1 + terminal[axis]
    sa, ca = math.sin(x[X_ATTITUDE]), math.cos(x[X_ATTITUDE])
    sb, cb = math.sin(x[X_ATTITUDE + 1]), math.cos(x[X_ATTITUDE + 1])
    # R^-1 = [[0, sa, ca cb], [1, 0, sb], [0, -ca, sa cb]] (base.kinematics_matrix_inverse)
    rates = (out[OUT_COMMAND_RATE], out[OUT_COMMAND_RATE + 1], out[OUT_COMMAND_RATE + 2])
    feedforward = (sa * rates[1] + ca * cb * rates[2], rates[0] + sb * rates[2],
                   -ca * rates[1] + sa * cb * rates[2])
    corrective = (sa * terminal[1] + ca * cb * terminal[2], terminal[0] + sb * terminal[2],
                  -ca * terminal[1] + sa * cb * terminal[2])
    for axis in range(3):
        feedback = state[ST_OMEGA_N + axis] - corrective[axis]
        state[ST_CLIPPED + axis] = 0.0
        if p[P_RATE_LIMIT_ON] != 0.0:
            # Only the corrective part is limited: the guidance feedforward passes.
            limit = p[P_RATE_LIMIT + axis]
            if abs(feedback) > limit:
                state[ST_CLIPPED + axis] = 1.0
                feedback = limit if feedback > 0.0 else -limit
        out[OUT_RATE_COMMAND + axis] = feedforward[axis] + feedback
    return filter_rate_command(state, p, phi, out)


def ftsmc_integrate(state, p, x, out, frozen0, frozen1, frozen2):
    """Euler update of omega_n (held on clipped or frozen axes) and rho1_hat."""
    sa, ca = math.sin(x[X_ATTITUDE]), math.cos(x[X_ATTITUDE])
    sb, cb = math.sin(x[X_ATTITUDE + 1]), math.cos(x[X_ATTITUDE + 1])
    gain = [0.0] * 3
    for axis in range(3):
        gain[axis] = (p[P_K1 + axis] + state[ST_RHO1]) * boundary_sign(
            out[OUT_S1 + axis], p[P_PHI1])
    period = p[P_PERIOD]
    increment = (-period * (sa * gain[1] + ca * cb * gain[2]),
                 -period * (gain[0] + sb * gain[2]),
                 -period * (-ca * gain[1] + sa * cb * gain[2]))
    frozen = (frozen0, frozen1, frozen2)
    for axis in range(3):
        if state[ST_CLIPPED + axis] == 0.0 and not frozen[axis]:
            state[ST_OMEGA_N + axis] = state[ST_OMEGA_N + axis] + increment[axis]
    state[ST_RHO1] = dead_zone_step(state[ST_RHO1], norm3(out, OUT_S1), p[P_DELTA1],
                                    p[P_GAMMA1], period, frozen0 or frozen1 or frozen2)


def gyroscopic(p, x, axis):
    """(omega x J0 omega)[axis]."""
    w0, w1, w2 = x[X_RATE], x[X_RATE + 1], x[X_RATE + 2]
    h0 = matrix_times(p, P_J0, w0, w1, w2, 0)
    h1 = matrix_times(p, P_J0, w0, w1, w2, 1)
    h2 = matrix_times(p, P_J0, w0, w1, w2, 2)
    if axis == 0:
        return w1 * h2 - w2 * h1
    if axis == 1:
        return w2 * h0 - w0 * h2
    return w0 * h1 - w1 * h0


def rate_reference(p, means, out, axis):
    """What the rate error e2 is taken from: the filter's x1 or omega_c itself."""
    if p[P_E2_FROM_FILTER] != 0.0:
        return means[axis]
    return out[OUT_RATE_COMMAND + axis]


def abftsmc_step(state, p, phi, x, out):
    """One ABFTSMC period (abftsmc.py): torque and diagnostics into ``out``."""
    if state[ST_STARTED] == 0.0:
        start_filters(state, x)
        for axis in range(3):
            state[ST_E2_Z0 + axis] = 0.0
            state[ST_E2_Z1 + axis] = 0.0
    means = ftsmc_rate_command(state, p, phi, x, out)
    period = p[P_PERIOD]
    demand = [0.0] * 3        # x2 - terminal
    for axis in range(3):
        e2 = x[X_RATE + axis] - rate_reference(p, means, out, axis)
        z0, z1 = levant_axis(state[ST_E2_Z0 + axis], state[ST_E2_Z1 + axis], e2,
                             p[P_E2_LIPSCHITZ], p[P_E2_WIDTH], p[P_LEVANT_LAMBDA0],
                             p[P_LEVANT_LAMBDA1], int(p[P_LEVANT_SUBSTEPS]), p[P_LEVANT_H],
                             p[P_LEVANT_CONTINUATION] != 0.0)
        state[ST_E2_Z0 + axis] = z0
        state[ST_E2_Z1 + axis] = z1
        terminal = p[P_LAMBDA21 + axis] * e2 + p[P_LAMBDA22 + axis] * sig(e2, p[P_A2])
        out[OUT_S2 + axis] = z1 + terminal
        out[OUT_RATE_ERROR + axis] = e2
        demand[axis] = means[3 + axis] - terminal
    saturated = [False] * 3
    gain = [0.0] * 3
    for axis in range(3):
        torque = (gyroscopic(p, x, axis)
                  + matrix_times(p, P_J0, demand[0], demand[1], demand[2], axis)
                  + state[ST_U_N + axis])
        out[OUT_TORQUE + axis] = torque
        if p[P_CONDITIONAL] != 0.0:
            saturated[axis] = abs(torque) > p[P_TORQUE_LIMIT]
        gain[axis] = (p[P_K2 + axis] + state[ST_RHO2]) * boundary_sign(out[OUT_S2 + axis],
                                                                       p[P_PHI2])
    for axis in range(3):
        if not saturated[axis]:
            state[ST_U_N + axis] = state[ST_U_N + axis] + (
                -period * matrix_times(p, P_J0, gain[0], gain[1], gain[2], axis))
    any_saturated = saturated[0] or saturated[1] or saturated[2]
    state[ST_RHO2] = dead_zone_step(state[ST_RHO2], norm3(out, OUT_S2), p[P_DELTA2],
                                    p[P_GAMMA2], period, any_saturated)
    ftsmc_integrate(state, p, x, out, saturated[0], saturated[1], saturated[2])
    out[OUT_ESTIMATES] = state[ST_RHO1]
    out[OUT_ESTIMATES + 1] = state[ST_RHO2]
    out[OUT_ESTIMATES + 2] = 0.0
    for axis in range(3):
        out[OUT_SATURATION + axis] = 1.0


def cabftsmc_step(state, p, phi, x, out):
    """One CABFTSMC period (cabftsmc.py): torque and diagnostics into ``out``."""
    if state[ST_STARTED] == 0.0:
        start_filters(state, x)
    means = ftsmc_rate_command(state, p, phi, x, out)
    period = p[P_PERIOD]
    stabilising = [0.0] * 3
    for axis in range(3):
        e2 = x[X_RATE + axis] - rate_reference(p, means, out, axis)
        out[OUT_S2 + axis] = e2
        out[OUT_RATE_ERROR + axis] = e2
    e2_norm = norm3(out, OUT_S2)
    for axis in range(3):
        e2 = out[OUT_S2 + axis]
        layer = abs(e2) if p[P_LAYER_PER_AXIS] != 0.0 else e2_norm
        switching = (p[P_K2 + axis] + state[ST_RHO2]) * e2 / (layer + p[P_PHI2])
        stabilising[axis] = (p[P_LAMBDA21 + axis] * e2 + p[P_LAMBDA22 + axis] * sig(e2, p[P_A2])
                             + switching)
    beta = state[ST_BETA]
    u_max = p[P_TORQUE_LIMIT]
    saturated = [False] * 3
    for axis in range(3):
        torque = (gyroscopic(p, x, axis)
                  + matrix_times(p, P_J0, means[3], means[4], means[5], axis)
                  - beta * matrix_times(p, P_J0, stabilising[0], stabilising[1],
                                        stabilising[2], axis))
        out[OUT_TORQUE + axis] = torque
        theta = 1.0
        if abs(torque) > u_max:
            theta = u_max / abs(torque)
        out[OUT_SATURATION + axis] = theta
        saturated[axis] = theta < 1.0
    any_saturated = saturated[0] or saturated[1] or saturated[2]
    conditional = p[P_CONDITIONAL] != 0.0
    state[ST_RHO2] = dead_zone_step(state[ST_RHO2], e2_norm, p[P_DELTA2], p[P_GAMMA2], period,
                                    conditional and any_saturated)
    if any_saturated or p[P_BETA_GATED] == 0.0:
        beta = dead_zone_step(beta, e2_norm, p[P_DELTA4], p[P_GAMMA4], period, False)
    if not any_saturated and p[P_LEAKAGE] > 0.0:
        # The leakage solved exactly over the period: never below 1 for any sigma4.
        beta = 1.0 + (beta - 1.0) * math.exp(-p[P_LEAKAGE] * period)
    if p[P_BETA_BOUND_ON] != 0.0 and beta > p[P_BETA_MAX]:
        beta = p[P_BETA_MAX]
    state[ST_BETA] = beta
    ftsmc_integrate(state, p, x, out, conditional and saturated[0],
                    conditional and saturated[1], conditional and saturated[2])
    out[OUT_ESTIMATES] = state[ST_RHO1]
    out[OUT_ESTIMATES + 1] = state[ST_RHO2]
    out[OUT_ESTIMATES + 2] = beta


def bosmc_step(state, p, phi, x, out):
    """One BOSMC period (bosmc.py): torque and diagnostics into ``out``."""
    if state[ST_STARTED] == 0.0:
        start_filters(state, x)
    command_rate(state, p, phi, x, out)
    demand = [0.0] * 3          # Omega_c' - c1 e1 - eta1 sign(e1)
    for axis in range(3):
        e1 = x[X_ATTITUDE + axis] - x[X_COMMAND + axis]
        out[OUT_S1 + axis] = e1
        demand[axis] = (out[OUT_COMMAND_RATE + axis] - p[P_C1 + axis] * e1
                        - p[P_ETA1 + axis] * sign(e1))
    sa, ca = math.sin(x[X_ATTITUDE]), math.cos(x[X_ATTITUDE])
    sb, cb = math.sin(x[X_ATTITUDE + 1]), math.cos(x[X_ATTITUDE + 1])
    out[OUT_RATE_COMMAND] = sa * demand[1] + ca * cb * demand[2]
    out[OUT_RATE_COMMAND + 1] = demand[0] + sb * demand[2]
    out[OUT_RATE_COMMAND + 2] = -ca * demand[1] + sa * cb * demand[2]
    means = filter_rate_command(state, p, phi, out)
    rate_demand = [0.0] * 3     # x2 - c2 e2 - eta2 sign(e2)
    for axis in range(3):
        e2 = x[X_RATE + axis] - means[axis]
        out[OUT_S2 + axis] = e2
        out[OUT_RATE_ERROR + axis] = e2
        rate_demand[axis] = means[3 + axis] - p[P_C2 + axis] * e2 - p[P_ETA2 + axis] * sign(e2)
    for axis in range(3):
        out[OUT_TORQUE + axis] = gyroscopic(p, x, axis) + matrix_times(
            p, P_J0, rate_demand[0], rate_demand[1], rate_demand[2], axis)
        out[OUT_ESTIMATES + axis] = 0.0
        out[OUT_SATURATION + axis] = 1.0
