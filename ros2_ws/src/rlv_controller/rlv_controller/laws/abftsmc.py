"""ABFTSMC: adaptive backstepping fast terminal sliding mode control (seed section 3).

Reconstructed from the seed's prose (docs/design.md section 6, "Control laws as
implemented"); the formulas of the paper were lost, so this is our reading of
it. Notation: Omega = [alpha, beta, sigma] (rad), omega = [p, q, r] (rad/s),
sig(x)^a = |x|^a sign(x), a = q/p with q < p positive odd integers,
R(alpha, beta) the kinematics matrix (Omega' = R omega), J0 the controller's
nominal inertia (kg m^2), |s| the Euclidean norm of a 3-vector s.

Outer (attitude) loop, e1 = Omega - Omega_c:
    s1 = e1' + lambda11 e1 + lambda12 sig(e1)^(q1/p1)
    omega_c = omega_eq + omega_n,
    omega_eq = R^-1 (Omega_c' - lambda11 e1 - lambda12 sig(e1)^(q1/p1))
    omega_n' = -R^-1 (k1 + rho1_hat) sat(s1 / phi1)  (integral of a switching term)
    rho1_hat' = gamma1 |s1|  if |s1| > delta1 else 0 (dead-zone law, seed eq. 56)
A second-order filter (seed eq. 26) on omega_c gives x1 ~ omega_c, x2 ~ omega_c'.

Inner (rate) loop, e2 = omega - x1:
    s2 = e2' + lambda21 e2 + lambda22 sig(e2)^(q2/p2)
    u  = u_eq + u_n,  u_eq = omega x J0 omega + J0 (x2 - lambda21 e2 - lambda22 sig(e2)^(q2/p2))
    u_n' = -J0 (k2 + rho2_hat) sat(s2 / phi2)
    rho2_hat' = gamma2 |s2|  if |s2| > delta2 else 0

sat(s / phi) = sign(s) outside the boundary layer |s| <= phi and s / phi inside
(``switching_boundary_s1`` phi1, ``switching_boundary_s2`` phi2; 0 gives the
paper's sign). With sign() the integrated relay and the lag of the loop
(filter on omega_c, differentiators, rate loop) sustain a ~4 Hz limit cycle
of 10-20 % of the torque limit (controller README, "Steady-state
oscillation"); with the layer, s1 and s2 reach the layer in finite time as
before and stay in it (practical finite-time convergence), the torque smooth.

e1' and e2' come from Levant robust differentiators with a saturated sign
(seed eq. 53-54, ``filters.LevantDifferentiator``), not from the model. The
command derivative Omega_c' comes from a second-order filter on the guidance
command (only the command is on the topic); e1 uses the raw command.

Sampling, as implemented. Omega_c' is the period mean of the command filter's
x2, and x1, x2 are the period means of the rate filter's x1 and x2 (the
filters are solved exactly with their input held over the period, see
``SecondOrderFilter.update``). The integrals (omega_n, u_n, rho_hat) are
explicit Euler over the control period, so the commanded torque is continuous
(seed Remark 6): a sample's torque and rate command use omega_n and u_n of the
previous samples, and the increments use rho_hat before its own update. On the
first sample the command filter starts at rest at the command, the rate filter
at rest at the measured rate, the e1 differentiator at e1 with zero derivative
(so e1' = 0 on that sample) and the e2 differentiator at zero; omega_n and u_n
start at zero, rho_hat at ``rho*_initial``.

OUR additions to the paper (``ADDITIONS``; the ``paper`` preset switches every one off).
Three are ON by default here, so the shipped ABFTSMC is not the paper's sign-switching
law: the boundary layers ``switching_boundary_s1`` phi1 and ``switching_boundary_s2`` phi2
(0 gives the paper's sign) and the Levant differentiators' linear continuation inside
their layer (``differentiator_linear_continuation``, ``filters.LevantDifferentiator``).
The next two are OFF here and ON in CABFTSMC:
- ``rate_command_limit_enabled``: elementwise magnitude limit
  (``rate_command_limit_radps``) on the corrective part of omega_c,
  omega_n - R^-1 (lambda11 e1 + lambda12 sig(e1)^(q1/p1)); the feedforward
  R^-1 Omega_c' is added after the limit so that guidance manoeuvres pass.
  omega_n is not integrated on a clipped axis.
- ``conditional_integration``: while the law's own command exceeds its
  knowledge of the actuator limit ``torque_limit_Nm`` on an axis, omega_n and
  u_n are not integrated on that axis and the adaptive laws are frozen
  (classic anti-windup by conditional integration).

adaptive_estimates diagnostic: [rho1_hat (rad/s^2), rho2_hat (rad/s^3), 0], after
this sample's update. saturation_degree diagnostic: ones (this law ignores saturation).
"""

from __future__ import annotations

from typing import Any

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_controller.laws import law_kernel as K
from rlv_controller.laws.base import Addition, ParameterSpec, check_odd_ratio, table
from rlv_controller.laws.filters import LevantDifferentiator
from rlv_controller.laws.kernel_law import KernelLaw, kernel_vector


def fast_terminal_manifold(loop: int, name: str, unit: str, per: str, linear, terminal,
                           maximum: float, switching, switching_unit: str,
                           normalised: str = '') -> dict[str, ParameterSpec]:
    """lambda<loop>1, lambda<loop>2, q<loop>, p<loop>, k<loop> of the manifold s<loop>."""
    s, a = f's{loop}', f'q{loop}/p{loop}'
    return table(
        ParameterSpec(f'lambda{loop}1', linear,
                      f'linear gain of the {name} manifold {s} {per} (1/s)', minimum=1e-3,
                      maximum=maximum, length=3, broadcast=True),
        ParameterSpec(f'lambda{loop}2', terminal,
                      f'terminal gain of the {name} manifold {s} ({unit}^(1-{a})/s)',
                      minimum=1e-4, maximum=maximum, length=3, broadcast=True),
        ParameterSpec(f'q{loop}', 5, f'numerator of the {name} terminal exponent {a} (odd)',
                      minimum=1, maximum=99),
        ParameterSpec(f'p{loop}', 7, f'denominator of the {name} terminal exponent {a} (odd)',
                      minimum=1, maximum=99),
        ParameterSpec(f'k{loop}', switching, f'fixed switching gain of '
                                  f'{"omega_n" if loop == 1 else "u_n"} {per}{normalised} '
                                  f'({switching_unit})',
                      minimum=0.0, maximum=maximum, length=3, broadcast=True),
    )


# The bench's additions to the attitude loop, shared by ABFTSMC and CABFTSMC.
OUTER_ADDITIONS = (
    Addition('switching_boundary_s1', 0.0, 'boundary layer phi1 on the switching term of '
             'omega_n (the seed integrates sign(s1), eq. 18)'),
    Addition('differentiator_linear_continuation', False, "the Levant differentiators' "
             '|e|^(1/2) held at phi^(1/2) inside their layer (seed eq. 54 keeps |e|^(1/2))'),
    Addition('rate_command_limit_enabled', False, 'limit on the corrective part of omega_c'),
    Addition('conditional_integration', False, 'omega_n, u_n and the adaptive laws frozen on an '
             'axis while the command exceeds torque_limit_Nm'),
    Addition('rate_error_from_filter', False, 'the rate error e2 = omega - x1, the filter\'s '
             'output (the seed\'s eq. 11: e2 = omega - omega_c, the filter gives only '
             'omega_c\', Remark 4)'),
)

# Shared by ABFTSMC and CABFTSMC: command processing and the attitude loop.
OUTER_PARAMETERS: dict[str, ParameterSpec] = table(
    *fast_terminal_manifold(1, 'attitude', 'rad', 'per channel', [1.1, 0.5, 1.1],
                             [0.55, 0.2, 0.55],
                             100.0, [0.005, 0.005, 0.005], 'rad/s^2').values(),
    ParameterSpec('switching_boundary_s1', 0.002, 'boundary layer phi1 of the omega_n switching '
                  'term, sat(s1/phi1); 0 = sign (rad/s)', minimum=0.0, maximum=10.0),
    ParameterSpec('gamma1', 0.05, 'adaptation rate of rho1_hat (1/s^2)', minimum=0.0, maximum=1e4),
    ParameterSpec('rho1_initial', 0.0, 'initial rho1_hat (rad/s^2)', minimum=0.0, maximum=100.0),
    ParameterSpec('delta1', 0.005, 'dead zone of the rho1_hat law on |s1| (rad/s)', minimum=0.0,
                  maximum=10.0),
    ParameterSpec('command_filter_natural_frequency_radps', 100.0, "natural frequency of the "
                  "filter giving Omega_c' from the command (rad/s)", minimum=0.1, maximum=1e4),
    ParameterSpec('command_filter_damping', 0.8, 'damping ratio of the command filter (-)',
                  minimum=0.05, maximum=10.0),
    ParameterSpec('rate_filter_natural_frequency_radps', 50.0, 'natural frequency of the '
                  'second-order filter on omega_c (rad/s)', minimum=0.1, maximum=1e4),
    ParameterSpec('rate_filter_damping', 0.8, 'damping ratio of the filter on omega_c (-)',
                  minimum=0.05, maximum=10.0),
    ParameterSpec('attitude_differentiator_lipschitz', 5.0, "Levant differentiator constant L "
                  "for e1, bound on |e1''| (rad/s^2)", minimum=1e-6, maximum=1e6),
    ParameterSpec('attitude_differentiator_boundary', 1e-3, 'saturation width phi of the e1 '
                  'differentiator (rad)', minimum=1e-9, maximum=1.0),
    ParameterSpec('internal_substep_s', 1e-3, 'longest internal Euler step of the Levant '
                  'differentiators (s)', minimum=1e-5, maximum=0.1),
    ParameterSpec('differentiator_linear_continuation', True, 'OUR addition: the Levant '
                  "differentiators hold |e|^(1/2) at phi^(1/2) inside their layer (linear there); "
                  "off: the seed's eq. 54"),
    ParameterSpec('rate_command_limit_enabled', False, 'OUR addition: limit the corrective part '
                  'of omega_c to rate_command_limit_radps'),
    ParameterSpec('rate_command_limit_radps', [0.12, 0.12, 0.12], 'magnitude limit of the '
                  'corrective part of omega_c per body axis (rad/s)', minimum=1e-3, maximum=10.0,
                  length=3, broadcast=True),
    ParameterSpec('conditional_integration', False, 'OUR addition: freeze integrators and '
                  'adaptive laws while the command exceeds torque_limit_Nm'),
    ParameterSpec('torque_limit_Nm', TORQUE_LIMIT_NM, "controller's knowledge of the actuator "
                  "limit u_max (N m)", minimum=1.0, maximum=1e9),
    ParameterSpec('rate_error_from_filter', True, 'OUR choice: the rate error e2 = omega - x1 '
                  "(the filtered omega_c); off: e2 = omega - omega_c (the seed's eq. 11)"),
)

INNER_FTSMC_PARAMETERS: dict[str, ParameterSpec] = table(
    *fast_terminal_manifold(2, 'rate', '(rad/s)', 'per axis', [15.0, 15.0, 15.0], [2.0, 2.0, 2.0],
                             1000.0, [0.2, 0.2, 0.2], 'rad/s^3',
                             normalised=', J0-normalised').values(),
    ParameterSpec('switching_boundary_s2', 0.02, 'boundary layer phi2 of the u_n switching term, '
                  'sat(s2/phi2); 0 = sign (rad/s^2)', minimum=0.0, maximum=100.0),
    ParameterSpec('gamma2', 1.0, 'adaptation rate of rho2_hat (1/s^2)', minimum=0.0, maximum=1e4),
    ParameterSpec('rho2_initial', 0.0, 'initial rho2_hat (rad/s^3)', minimum=0.0, maximum=1000.0),
    ParameterSpec('delta2', 0.02, 'dead zone of the rho2_hat law on |s2| (rad/s^2)', minimum=0.0,
                  maximum=100.0),
    ParameterSpec('rate_differentiator_lipschitz', 50.0, "Levant differentiator constant L for "
                  "e2, bound on |e2''| (rad/s^3)", minimum=1e-6, maximum=1e7),
    ParameterSpec('rate_differentiator_boundary', 0.01, 'saturation width phi of the e2 '
                  'differentiator (rad/s)', minimum=1e-9, maximum=10.0),
)


def outer_values(params: dict[str, Any], period_s: float) -> dict[int, float]:
    """The attitude loop's part of the kernel's parameters (``law_kernel.P_*``)."""
    differentiator = LevantDifferentiator(params['attitude_differentiator_lipschitz'],
                                          params['attitude_differentiator_boundary'], period_s,
                                          max_substep_s=params['internal_substep_s'],
                                          linear_continuation=params[
                                              'differentiator_linear_continuation'])
    return {
        **kernel_vector(K.P_LAMBDA11, params['lambda11']),
        **kernel_vector(K.P_LAMBDA12, params['lambda12']),
        K.P_A1: params['q1'] / params['p1'], **kernel_vector(K.P_K1, params['k1']),
        K.P_PHI1: params['switching_boundary_s1'], K.P_GAMMA1: params['gamma1'],
        K.P_DELTA1: params['delta1'],
        K.P_E1_LIPSCHITZ: params['attitude_differentiator_lipschitz'],
        K.P_E1_WIDTH: params['attitude_differentiator_boundary'],
        K.P_LEVANT_LAMBDA0: differentiator.lambda0, K.P_LEVANT_LAMBDA1: differentiator.lambda1,
        K.P_LEVANT_SUBSTEPS: differentiator.substeps, K.P_LEVANT_H: differentiator.h,
        K.P_RATE_LIMIT_ON: params['rate_command_limit_enabled'],
        **kernel_vector(K.P_RATE_LIMIT, params['rate_command_limit_radps']),
        K.P_CONDITIONAL: params['conditional_integration'],
        K.P_TORQUE_LIMIT: params['torque_limit_Nm'],
        K.P_LEVANT_CONTINUATION: params['differentiator_linear_continuation'],
        K.P_E2_FROM_FILTER: params['rate_error_from_filter'],
    }


class FtsmcLaw(KernelLaw):
    """Frame of ABFTSMC and CABFTSMC: the shared attitude loop (``law_kernel.
    ftsmc_rate_command``, ``ftsmc_integrate``), then the law's own rate loop."""

    @classmethod
    def check_params(cls, params):
        check_odd_ratio(params, 'q1', 'p1')
        check_odd_ratio(params, 'q2', 'p2')

    def kernel_parameters(self) -> dict[int, float]:
        return {**outer_values(self.params, self.dt), **self.inner_parameters()}

    def inner_parameters(self) -> dict[int, float]:
        raise NotImplementedError

    def initial_state(self, state) -> None:
        state[K.ST_RHO1] = float(self.params['rho1_initial'])


class ABFTSMC(FtsmcLaw):
    """Adaptive backstepping fast terminal sliding mode control (paper's Case 1 law)."""

    NAME = 'abftsmc'
    PARAMETERS = {**OUTER_PARAMETERS, **INNER_FTSMC_PARAMETERS}
    ADDITIONS = (*OUTER_ADDITIONS,
                 Addition('switching_boundary_s2', 0.0, 'boundary layer phi2 on the switching '
                          'term of u_n (the seed integrates sign(s2), eq. 30)'))
    KERNEL = 'abftsmc_step'

    def inner_parameters(self) -> dict[int, float]:
        p = self.params
        return {**kernel_vector(K.P_LAMBDA21, p['lambda21']),
                **kernel_vector(K.P_LAMBDA22, p['lambda22']), K.P_A2: p['q2'] / p['p2'],
                **kernel_vector(K.P_K2, p['k2']), K.P_PHI2: p['switching_boundary_s2'],
                K.P_GAMMA2: p['gamma2'], K.P_DELTA2: p['delta2'],
                K.P_E2_LIPSCHITZ: p['rate_differentiator_lipschitz'],
                K.P_E2_WIDTH: p['rate_differentiator_boundary']}

    def initial_state(self, state) -> None:
        super().initial_state(state)
        state[K.ST_RHO2] = float(self.params['rho2_initial'])
