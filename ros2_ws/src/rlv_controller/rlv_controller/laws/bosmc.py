"""BOSMC: backstepping ordinary sliding mode control, the paper's baseline.

Linear manifolds s1 = e1 = Omega - Omega_c and s2 = e2 = omega - x1 with plain
sign() switching (seed section 5, Case 1 comparison; docs/design.md section 6,
"Control laws as implemented"):

    omega_c = R^-1 (Omega_c' - c1 e1 - eta1 sign(e1))
    u       = omega x J0 omega + J0 (x2 - c2 e2 - eta2 sign(e2))

x1, x2 come from the same second-order filter on omega_c as in ABFTSMC and
Omega_c' from the same command filter (period means; on the first sample the
command filter starts at rest at the command and the rate filter at rest at
the measured rate, see ``abftsmc``). The switching gains eta1 (rad/s) and
eta2 (rad/s^2) must dominate the uncertainty; the discontinuous sign() makes
the rates and torques chatter at the control rate - by design, it is the
comparison that shows what ABFTSMC's integrated switching removes.

adaptive_estimates diagnostic: zeros (no adaptation); saturation_degree: ones.
"""

from __future__ import annotations

from rlv_controller.laws import law_kernel as K
from rlv_controller.laws.abftsmc import OUTER_PARAMETERS
from rlv_controller.laws.base import ParameterSpec, table
from rlv_controller.laws.kernel_law import KernelLaw, kernel_vector

_SHARED = ('command_filter_natural_frequency_radps', 'command_filter_damping',
           'rate_filter_natural_frequency_radps', 'rate_filter_damping')


class BOSMC(KernelLaw):
    """Baseline with linear manifolds and sign switching (it chatters)."""

    NAME = 'bosmc'
    PARAMETERS = table(
        ParameterSpec('c1', [1.0, 1.0, 1.0], 'linear attitude gain per channel (1/s)',
                      minimum=1e-3, maximum=100.0, length=3, broadcast=True),
        ParameterSpec('eta1', [0.01, 0.01, 0.01], 'attitude switching gain per channel (rad/s)',
                      minimum=0.0, maximum=10.0, length=3, broadcast=True),
        ParameterSpec('c2', [15.0, 15.0, 15.0], 'linear rate gain per axis (1/s)', minimum=1e-3,
                      maximum=1000.0, length=3, broadcast=True),
        ParameterSpec('eta2', [0.1, 0.1, 0.1], 'rate switching gain per axis, J0-normalised '
                      '(rad/s^2)', minimum=0.0, maximum=100.0, length=3, broadcast=True),
        *(OUTER_PARAMETERS[name] for name in _SHARED),
    )

    KERNEL = 'bosmc_step'

    def kernel_parameters(self) -> dict[int, float]:
        p = self.params
        return {**kernel_vector(K.P_C1, p['c1']), **kernel_vector(K.P_ETA1, p['eta1']),
                **kernel_vector(K.P_C2, p['c2']), **kernel_vector(K.P_ETA2, p['eta2'])}
