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

import numpy as np

from rlv_controller.laws.abftsmc import OUTER_PARAMETERS
from rlv_controller.laws.base import (
    ControlLaw,
    ControlOutput,
    ParameterSpec,
    kinematics_matrix_inverse,
    table,
)
from rlv_controller.laws.filters import SecondOrderFilter

_SHARED = ('command_filter_natural_frequency_radps', 'command_filter_damping',
           'rate_filter_natural_frequency_radps', 'rate_filter_damping')


class BOSMC(ControlLaw):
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

    def reset(self) -> None:
        p = self.params
        self.command_filter = SecondOrderFilter(p['command_filter_natural_frequency_radps'],
                                                p['command_filter_damping'], self.dt)
        self.rate_filter = SecondOrderFilter(p['rate_filter_natural_frequency_radps'],
                                             p['rate_filter_damping'], self.dt)
        self.started = False

    def step(self, attitude_rad, body_rate_radps, command_rad) -> ControlOutput:
        p = self.params
        attitude = np.asarray(attitude_rad, dtype=float)
        omega = np.asarray(body_rate_radps, dtype=float)
        command = np.asarray(command_rad, dtype=float)
        if not self.started:
            self.command_filter.reset(command)
            self.rate_filter.reset(omega)
            self.started = True
        self.command_filter.update(command)
        command_rate = self.command_filter.x2_mean
        e1 = attitude - command
        omega_c = kinematics_matrix_inverse(attitude[0], attitude[1]) @ (
            command_rate - p['c1'] * e1 - p['eta1'] * np.sign(e1))
        self.rate_filter.update(omega_c)
        x1, x2 = self.rate_filter.x1_mean, self.rate_filter.x2_mean
        e2 = omega - x1
        torque = np.cross(omega, self.J0 @ omega) + self.J0 @ (
            x2 - p['c2'] * e2 - p['eta2'] * np.sign(e2))
        return ControlOutput(torque, {
            's1': e1, 's2': e2.copy(), 'rate_command': omega_c, 'filtered_rate_command': x1.copy(),
            'rate_error': e2.copy(), 'command_rate': command_rate.copy(),
            'adaptive_estimates': np.zeros(3), 'saturation_degree': np.ones(3),
        })
