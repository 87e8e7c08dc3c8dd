"""Industry baselines: nonlinear dynamic inversion (NDI) with a PI outer loop, and its
sensor-based form, incremental NDI (INDI). Not laws of the paper: the question they answer
is whether CABFTSMC beats standard flight-control practice (docs/baselines.md).

Notation as in ``abftsmc``: Omega = [alpha, beta, sigma] (rad), omega = [p, q, r] (rad/s),
R(alpha, beta) the kinematics matrix (Omega' = R omega), J0 the nominal inertia (kg m^2).

Outer loop (both laws), e1 = Omega - Omega_c, a PI on the attitude error through the
kinematics:
    omega_c = R^-1 Omega_c' - lim(R^-1 (kp e1 + ki integral(e1)))
Omega_c' is the command filter's period mean (as in every law of the bench); lim is the
elementwise limit ``rate_command_limit_radps`` of the corrective part, on by default as in
CABFTSMC (the guidance feedforward passes). The second-order filter on omega_c gives
x1 ~ omega_c, x2 ~ omega_c' (the same filter as the other laws). Rate loop, e2 = omega - x1:
    nu = x2 - k_omega e2                                   (demanded angular acceleration)
NDI-PI:  u = omega x J0 omega + J0 nu
INDI:    u = u0_f + J0 (nu - omega'_f)
omega'_f is the derivative of the measured rate through a second-order low-pass H(s) =
wm^2 / (s^2 + 2 zeta_m wm s + wm^2) (``measurement_filter_*``: its x2, period mean); u0_f
is the torque the law believes acted, through the same H(s) (its x1, period mean), so the
two carry the same delay (the standard INDI synchronisation). u0 is the law's own previous
command through a nominal first-order actuator y_k = a y_(k-1) + (1 - a) u_(k-1),
a = exp(-2 pi f T) (``actuator_model_bandwidth_hz`` f; 0: the ideal actuator, a = 0), then
clipped to its knowledge of the limit ``torque_limit_Nm``: the law is not given the applied
torque.

Saturation: conditional integration, not pseudo-control hedging. While the law's own
command exceeds ``torque_limit_Nm`` on any axis, or the corrective rate is limited, the
integral of e1 is held on every channel (the kinematics couple channels and axes). It is
the anti-windup CABFTSMC's bench form uses (``conditional_integration``), so the comparison
is between control laws, not between anti-windup schemes; hedging would also move the
reference the guidance gives, which no other law of the bench does. INDI's inner loop needs
no anti-windup of its own: u0 is the clipped torque, so the increment never accumulates
beyond the limit.

Gains: the same closed-loop bandwidth as CABFTSMC's linear part (``bandwidth_gains``). The
rate loop e2' = -k_omega e2 has CABFTSMC's linear rate pole, k_omega = lambda21 (1/s). The
attitude loop e1' = -kp e1 - ki integral(e1) (the ideal inner loop) has the poles -lambda11,
CABFTSMC's linear attitude pole, and -w_i, the integral's, w_i = lambda11 / 4:
kp = lambda11 + w_i, ki = lambda11 w_i. The terminal and switching terms of CABFTSMC have no
counterpart. (A crossover rule, kp (s + w_i) / s^2 crossing 0 dB at lambda11, put both poles
near lambda11 / 2: settling 7 s on Case 2 against CABFTSMC's 2.7 s.)

Sampling: as in ``abftsmc`` (filters solved exactly with their input held over the period,
the integral explicit Euler, a sample's torque from the integral before its update). On the
first sample the command filter starts at rest at the command, the rate and measurement
filters at rest at the measured rate, the integral, the torque filter, the actuator model and
the previous command at zero.

Diagnostics: s1 = e1, s2 = rate_error = e2, adaptive_estimates = the integral of e1 (rad s)
after this sample's update, saturation_degree theta_i = min(1, torque_limit_Nm / |u_i|).
"""

from __future__ import annotations

import math

from rlv_controller.laws import law_kernel as K
from rlv_controller.laws import law_kernel_ndi as N
from rlv_controller.laws.abftsmc import OUTER_PARAMETERS
from rlv_controller.laws.base import ParameterSpec, table
from rlv_controller.laws.filters import SecondOrderFilter
from rlv_controller.laws.kernel_law import KernelLaw, kernel_vector

INTEGRAL_POLE_FRACTION = 0.25     # the integral's pole w_i as a fraction of lambda11


def bandwidth_gains(linear_pole_radps: float) -> tuple[float, float]:
    """(kp, ki) of the PI whose attitude loop s^2 + kp s + ki has the poles -lambda11 and
    -w_i = -lambda11 / 4: (s + lambda11)(s + w_i)."""
    integral_pole = INTEGRAL_POLE_FRACTION * linear_pole_radps
    return linear_pole_radps + integral_pole, linear_pole_radps * integral_pole


def _cabftsmc_default(name: str) -> list[float]:
    from rlv_controller.laws.cabftsmc import CABFTSMC
    return list(CABFTSMC.PARAMETERS[name].default)


_LINEAR_POLE = _cabftsmc_default('lambda11')
_SHARED = ('command_filter_natural_frequency_radps', 'command_filter_damping',
           'rate_filter_natural_frequency_radps', 'rate_filter_damping',
           'rate_command_limit_radps', 'torque_limit_Nm')

NDI_PARAMETERS = table(
    ParameterSpec('kp', [round(bandwidth_gains(w)[0], 6) for w in _LINEAR_POLE],
                  'proportional gain of the attitude PI per channel; default: the poles '
                  "CABFTSMC's lambda11 and a quarter of it (1/s)", minimum=1e-3,
                  maximum=100.0, length=3, broadcast=True),
    ParameterSpec('ki', [round(bandwidth_gains(w)[1], 6) for w in _LINEAR_POLE],
                  'integral gain of the attitude PI per channel (1/s^2)', minimum=0.0,
                  maximum=100.0, length=3, broadcast=True),
    ParameterSpec('rate_gain', _cabftsmc_default('lambda21'), 'rate loop gain k_omega per '
                  "axis; default: CABFTSMC's lambda21 (1/s)", minimum=1e-3, maximum=1000.0,
                  length=3, broadcast=True),
    ParameterSpec('conditional_integration', True, 'hold the integral while the command '
                  'exceeds torque_limit_Nm (anti-windup)'),
    ParameterSpec('rate_command_limit_enabled', True, 'limit the corrective part of omega_c '
                  'to rate_command_limit_radps (as CABFTSMC)'),
    *(OUTER_PARAMETERS[name] for name in _SHARED),
)


class NDIPI(KernelLaw):
    """Nonlinear dynamic inversion with J0, a PI outer loop and conditional integration."""

    NAME = 'ndi_pi'
    KERNEL = 'ndi_pi_step'
    KERNEL_MODULE = N
    STATE_SIZE = N.NDI_STATE_SIZE
    PARAMETER_SIZE = N.NDI_PARAMETER_SIZE
    PARAMETERS = NDI_PARAMETERS
    OF_THE_PAPER = False

    def kernel_parameters(self) -> dict[int, float]:
        p = self.params
        return {**kernel_vector(N.NDI_P_KP, p['kp']), **kernel_vector(N.NDI_P_KI, p['ki']),
                **kernel_vector(N.NDI_P_RATE_GAIN, p['rate_gain']),
                N.NDI_P_TORQUE_LIMIT: p['torque_limit_Nm'],
                N.NDI_P_CONDITIONAL: p['conditional_integration'],
                N.NDI_P_RATE_LIMIT_ON: p['rate_command_limit_enabled'],
                **kernel_vector(N.NDI_P_RATE_LIMIT, p['rate_command_limit_radps']),
                N.NDI_P_ACTUATOR_POLE: self.actuator_pole()}

    def actuator_pole(self) -> float:
        return 0.0

    def extra_transitions(self) -> list[float]:
        return [0.0] * K.FILTER_SIZE       # no measurement filter


class INDI(NDIPI):
    """Incremental NDI: the torque increment from the filtered angular acceleration."""

    NAME = 'indi'
    KERNEL = 'indi_step'
    PARAMETERS = table(
        *NDI_PARAMETERS.values(),
        ParameterSpec('measurement_filter_natural_frequency_radps', 50.0, 'natural frequency of '
                      'the second-order filter on the measured rate and on u0 (rad/s)',
                      minimum=0.1, maximum=1e4),
        ParameterSpec('measurement_filter_damping', 0.8, 'damping ratio of that filter (-)',
                      minimum=0.05, maximum=10.0),
        ParameterSpec('actuator_model_bandwidth_hz', 0.0, "bandwidth of the law's nominal "
                      'first-order actuator model; 0 = ideal (Hz)', minimum=0.0, maximum=1e4),
    )

    def actuator_pole(self) -> float:
        bandwidth = self.params['actuator_model_bandwidth_hz']
        return math.exp(-2.0 * math.pi * bandwidth * self.dt) if bandwidth > 0.0 else 0.0

    def extra_transitions(self) -> list[float]:
        p = self.params
        return SecondOrderFilter(p['measurement_filter_natural_frequency_radps'],
                                 p['measurement_filter_damping'], self.dt).kernel_rows()
