"""CABFTSMC: constrained adaptive backstepping fast terminal SMC (seed section 4).

Reconstructed from the seed's prose (docs/design.md section 6, "Control laws
as implemented"); the formulas were lost, so this is our reading. The attitude
loop, its sampling and its first-sample initialisation are ABFTSMC's
(``abftsmc.FtsmcAttitudeLoop``: s1, omega_c = omega_eq + omega_n, rho1_hat,
second-order filter giving x1 ~ omega_c, x2 ~ omega_c').

Inner loop. The actuator is modelled as sat(u) = Theta u, Theta = diag(theta_i),
theta_i = min(1, u_max / |u_i|) in [theta_min, 1] (the saturation degree); with
an unknown theta_min the closed-loop gain of any feedback term is reduced by
Theta, so the stabilising part is scaled by an adaptive estimate beta_hat of
1 / theta_min. The seed's CABFTSMC acts on the rate error itself (it
differentiates e2, eq. 45), with the boundary-layer switching term of Remark 9:

    e2 = omega - x1       (the paper preset: omega - omega_c, seed eq. 11)
    u  = omega x J0 omega + J0 x2
         - beta_hat J0 (lambda21 e2 + lambda22 sig(e2)^(q2/p2)
                        + (k3 + rho3_hat) e2 / (|e2| + epsilon))    (elementwise layer;
                                          the paper preset: ||e2||, Remark 9's vector form)
    rho3_hat' = gamma3 |e2|  if |e2| > delta3 else 0                (seed eq. 47, 56)
    theta_i = min(1, torque_limit_Nm / |u_i|)
    beta_hat' = gamma4 |e2|          while some theta_i < 1 and |e2| > delta4
    beta_hat' = -sigma4 (beta_hat - 1)  while every theta_i = 1 (no saturation)

(|e2| in the adaptive laws is the Euclidean norm, elementwise in the boundary
layer; the sample's torque uses rho3_hat and beta_hat before their update,
which is explicit Euler over the period like the other integrals, except the
leakage: beta_hat <- 1 + (beta_hat - 1) exp(-sigma4 T), its exact solution.)

rho3_hat estimates the bound of the lumped uncertainty (inertia error,
disturbance, filter error); beta_hat estimates 1/theta_min; both use the
revised dead-zone laws (seed eq. 56) so they stop growing once the error is
small. beta_hat is the saturation-degree estimate: it rises while the actuator
saturates (the rate error it cannot remove drives it) and leaks back to 1 at
the rate ``inv_theta_leakage_per_s`` (sigma4) once no axis saturates, so the
loop gain returns to its nominal value after a saturated transient (our reading
of "adaptive compensation of the saturation degree": the seed's law, only
rising, left beta_hat at its peak for the rest of the run). The ``s2`` diagnostic
is e2 (the sliding variable of this inner loop);
``saturation_degree`` is theta_i computed from the law's own command and its
knowledge ``torque_limit_Nm`` of the actuator; ``adaptive_estimates`` is
[rho1_hat (rad/s^2), rho3_hat (rad/s^2), beta_hat = estimate of 1/theta_min (-)].

OUR additions to the paper (``ADDITIONS``, every one switchable; the ``paper`` preset
switches them all off). ABFTSMC's attitude-loop additions (the boundary layer phi1, the
Levant differentiator's linear continuation) are on here too, and so are beta_hat's
gating (``inv_theta_gated``: it rises only while some theta_i < 1, theta computed from
the known ``torque_limit_Nm``, where the seed's premise is an unknown theta_min) and its
leakage back to 1 (``inv_theta_leakage_per_s``). The first two below default ON here,
kept because without them Case 2 saturates twice as long or oscillates by up to 6 %
of the limit (controller README, "Saturation mechanism"):
- ``rate_command_limit_enabled``: elementwise limit on the corrective part of
  omega_c (``rate_command_limit_radps``, the guidance feedforward passes), sized
  so that the limited torque can still stop the vehicle; omega_n is held on a
  clipped axis.
- ``conditional_integration``: while theta_i < 1 (command beyond the limit),
  omega_n is held on that axis and rho1_hat, rho3_hat are frozen - the outer
  loop otherwise winds up because the rate cannot follow omega_c.
- ``inv_theta_bound_enabled`` (default OFF): beta_hat is kept <= inv_theta_max.
  No longer needed with the leakage (beta_hat peaks at 1.03 on Case 2 and
  returns to 1); left as a guard for long saturated stretches.
"""

from __future__ import annotations

from dataclasses import replace

from rlv_controller.laws import law_kernel as K
from rlv_controller.laws.abftsmc import OUTER_ADDITIONS, OUTER_PARAMETERS, FtsmcLaw
from rlv_controller.laws.base import Ablation, Addition, ParameterSpec, table
from rlv_controller.laws.kernel_law import kernel_vector

# Our additions to the outer loop that CABFTSMC switches on (controller README,
# "Saturation mechanism").
ON_IN_CABFTSMC = ('rate_command_limit_enabled', 'conditional_integration')


class CABFTSMC(FtsmcLaw):
    """Saturation-aware law (paper's Case 2); the default controller."""

    NAME = 'cabftsmc'
    KERNEL = 'cabftsmc_step'
    ADDITIONS = (
        *OUTER_ADDITIONS,
        Addition('inv_theta_gated', False, 'beta_hat rises only while some theta_i < 1, theta '
                 'computed from a known u_max (the seed: theta_min unknown, beta_hat rises '
                 'whenever |e2| > delta4)'),
        Addition('inv_theta_leakage_per_s', 0.0, 'beta_hat leaks back to 1 while nothing '
                 'saturates (the seed\'s beta_hat only rises)'),
        Addition('inv_theta_bound_enabled', False, 'upper bound inv_theta_max on beta_hat'),
        Addition('boundary_layer_per_axis', False, 'the switching term e2_i/(|e2_i| + eps) per '
                 'axis (Remark 9: the vector form e2/(||e2|| + eps))'),
    )
    # The paper's own elements, each taken out by gains alone (docs/baselines.md).
    ABLATIONS = (
        Ablation('terminal', {'q1': 1, 'p1': 1, 'q2': 1, 'p2': 1}, 'the fast-terminal power '
                 'terms lambda sig(e)^(q/p) replaced by their linear part lambda e (q/p = 1)'),
        Ablation('adaptive', {'gamma1': 0.0, 'gamma3': 0.0}, 'the uncertainty-bound estimates '
                 'rho1_hat, rho3_hat frozen at their initial values'),
        Ablation('beta', {'gamma4': 0.0, 'inv_theta_initial': 1.0}, 'the saturation-degree '
                 'estimate beta_hat fixed at 1 (gamma4 = 0)'),
    )
    PARAMETERS = table(
        *(replace(spec, default=True) if spec.name in ON_IN_CABFTSMC else spec
          for spec in OUTER_PARAMETERS.values()),
        ParameterSpec('lambda21', [15.0, 15.0, 15.0], 'linear gain on the rate error e2 per axis '
                      '(1/s)', minimum=1e-3, maximum=1000.0, length=3, broadcast=True),
        ParameterSpec('lambda22', [2.0, 2.0, 2.0], 'terminal gain on e2 ((rad/s)^(1-q2/p2)/s)',
                      minimum=0.0, maximum=1000.0, length=3, broadcast=True),
        ParameterSpec('q2', 5, 'numerator of the rate terminal exponent q2/p2 (odd)', minimum=1,
                      maximum=99),
        ParameterSpec('p2', 7, 'denominator of the rate terminal exponent q2/p2 (odd)', minimum=1,
                      maximum=99),
        ParameterSpec('k3', [0.02, 0.02, 0.02], 'fixed switching gain of the boundary-layer '
                      'term, J0-normalised (rad/s^2)', minimum=0.0, maximum=1000.0, length=3,
                      broadcast=True),
        ParameterSpec('epsilon', 0.005, 'boundary-layer width on |e2| (rad/s)', minimum=1e-6,
                      maximum=10.0),
        ParameterSpec('boundary_layer_per_axis', True, 'OUR choice: the switching term '
                      "e2_i/(|e2_i| + epsilon) per axis; off: Remark 9's e2/(||e2|| + epsilon)"),
        ParameterSpec('gamma3', 0.5, 'adaptation rate of rho3_hat (1/s)', minimum=0.0,
                      maximum=1e4),
        ParameterSpec('rho3_initial', 0.0, 'initial rho3_hat (rad/s^2)', minimum=0.0,
                      maximum=1000.0),
        ParameterSpec('delta3', 0.002, 'dead zone of the rho3_hat law on |e2| (rad/s)',
                      minimum=0.0, maximum=10.0),
        ParameterSpec('gamma4', 1.0, 'adaptation rate of beta_hat = 1/theta_min estimate (s/rad)',
                      minimum=0.0, maximum=1e4),
        ParameterSpec('inv_theta_initial', 1.0, 'initial beta_hat (-)', minimum=1.0,
                      maximum=1000.0),
        ParameterSpec('delta4', 0.01, 'dead zone of the beta_hat law on |e2| (rad/s)', minimum=0.0,
                      maximum=10.0),
        ParameterSpec('inv_theta_bound_enabled', False, 'OUR addition: keep beta_hat <= '
                      'inv_theta_max'),
        ParameterSpec('inv_theta_max', 2.0, 'upper bound of beta_hat (-)', minimum=1.0,
                      maximum=1000.0),
        ParameterSpec('inv_theta_leakage_per_s', 1.0, 'OUR addition: rate sigma4 at which '
                      'beta_hat returns to 1 while nothing saturates; 0 = off (1/s)',
                      minimum=0.0, maximum=1e3),
        ParameterSpec('inv_theta_gated', True, 'OUR addition: beta_hat rises only while some '
                      'theta_i < 1, theta from the known torque_limit_Nm; off: the seed\'s law, '
                      'rising whenever |e2| > delta4 (theta_min unknown)'),
    )

    @classmethod
    def check_params(cls, params):
        super().check_params(params)
        if (params['inv_theta_initial'] > params['inv_theta_max']
                and params['inv_theta_bound_enabled']):
            raise ValueError(f"parameter 'inv_theta_initial' = "
                             f"{params['inv_theta_initial']} must not "
                             f"exceed 'inv_theta_max' = {params['inv_theta_max']}")

    def inner_parameters(self) -> dict[int, float]:
        p = self.params
        return {**kernel_vector(K.P_LAMBDA21, p['lambda21']),
                **kernel_vector(K.P_LAMBDA22, p['lambda22']), K.P_A2: p['q2'] / p['p2'],
                **kernel_vector(K.P_K2, p['k3']), K.P_PHI2: p['epsilon'],
                K.P_GAMMA2: p['gamma3'], K.P_DELTA2: p['delta3'], K.P_GAMMA4: p['gamma4'],
                K.P_DELTA4: p['delta4'], K.P_BETA_BOUND_ON: p['inv_theta_bound_enabled'],
                K.P_BETA_MAX: p['inv_theta_max'], K.P_LEAKAGE: p['inv_theta_leakage_per_s'],
                K.P_BETA_GATED: p['inv_theta_gated'],
                K.P_LAYER_PER_AXIS: p['boundary_layer_per_axis']}

    def initial_state(self, state) -> None:
        super().initial_state(state)
        state[K.ST_RHO2] = float(self.params['rho3_initial'])
        state[K.ST_BETA] = float(self.params['inv_theta_initial'])
