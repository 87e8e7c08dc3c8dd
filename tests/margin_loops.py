"""Loops with margins known in closed form, for the margin tests of both tiers (no ROS).

The PD law of ``law_plugins`` (u = -J0 (kp R^-1 (Omega - Omega_c) + kd omega)) on the
rigid body (J = J0, no disturbance, no trajectory, no limit) at a steady hold: linearised,
eta = R^-1 dOmega and omega obey eta' = omega, omega' = J^-1 u, so with equal gains on
every axis the loop at the plant input is l(z) I. The bench holds the torque computed from
the state of t_k over [t_k, t_k+1] (zero-order hold) and RK4 integrates the double
integrator exactly, so per axis, with x = (eta, omega):

    x_k+1 = [[1, T], [0, 1]] x_k + [T^2/2, T] v_k,   c_k = -(kp eta_k + kd omega_k)

    l(z) = (kp T^2 (z + 1) / 2 + kd T (z - 1)) / (z - 1)^2 * z^-N

with N steps of actuator delay (the command of k acts at k + N).
"""

from __future__ import annotations

import math

import control
import numpy as np
from direct_runs import write_scenario

from rlv_sil import scenario as scenarios

PERIOD_S = 0.01
PD_GAINS = {'kp': 50.0, 'kd': 20.0}
# Started at the reference guidance's first hold (10 deg, 0, 20 deg until 10 s): no
# initial transient to leak into the lines.
RIGID_BODY = {'inertia_error_scale': 0.0, 'disturbance_model': 'none',
              'translational_dynamics': False, 'initial_attitude_deg': [10.0, 0.0, 20.0]}
# The window inside that hold; its first period (left out) holds the loop's transient to
# the excitation's start (closed-loop poles -2.9 and -17 /s).
WINDOW = {'excitation_signal': 'multisine', 'excitation_start_s': 2.0,
          'excitation_duration_s': 8.0, 'excitation_period_s': 2.0,
          'excitation_min_hz': 0.5, 'excitation_max_hz': 40.0, 'excitation_lines': 40}


def pd_loop(delay_steps: int = 0, kp: float = PD_GAINS['kp'], kd: float = PD_GAINS['kd'],
            period_s: float = PERIOD_S) -> control.TransferFunction:
    """l(z) of the module docstring, a discrete transfer function."""
    T = period_s
    loop = control.tf([kp * T * T / 2 + kd * T, kp * T * T / 2 - kd * T], [1.0, -2.0, 1.0], T)
    return loop * control.tf([1.0], [1.0] + [0.0] * delay_steps, T)


def analytic_margins(loop, low_hz: float, high_hz: float) -> dict:
    """python-control's margins of ``loop`` with the crossings inside [low_hz, high_hz]
    (the double integrator's phase tends to -180 deg at DC: a crossing no grid holds)."""
    gm, pm, _, w_180, w_c, _ = control.stability_margins(loop, returnall=True)
    inside = [(g, w) for g, w in zip(np.atleast_1d(gm), np.atleast_1d(w_180))
              if low_hz <= w / (2 * math.pi) <= high_hz]
    upper = [(g, w) for g, w in inside if g > 1.0]
    (phase, crossover), = zip(np.atleast_1d(pm), np.atleast_1d(w_c))
    return {'upper_gain_margin_db': 20 * math.log10(min(upper)[0]) if upper else None,
            'upper_gain_crossover_hz': min(upper)[1] / (2 * math.pi) if upper else None,
            'phase_margin_deg': float(phase), 'gain_crossover_hz': crossover / (2 * math.pi),
            'delay_margin_s': math.radians(phase) / crossover}


def rigid_body_scenario_file(directory, name: str, **keys) -> str:
    """A scenario file of the rigid body without a torque limit (``keys``: scenario keys,
    e.g. controller and controller_gains), for scripts/margins.sh --scenario."""
    return write_scenario(directory, name, plant={**RIGID_BODY, 'torque_limit_mode': 'none'},
                          **keys)


# scripts/margins.sh's options for WINDOW, one amplitude
WINDOW_OPTIONS = ['--at', '2', '--period', '2', '--periods', '4', '--min-hz', '0.5',
                  '--max-hz', '40', '--lines', '40']


def pd_scenario(law: str, axis: int, amplitude_Nm: float = 5.0e3, delay_steps: int = 0,
                duration_s: float = 10.0, window: dict | None = None):
    """The PD ``law`` on the rigid body with the excitation on ``axis``."""
    amplitude = [0.0] * 3
    amplitude[axis] = amplitude_Nm
    return scenarios.apply_overrides(
        scenarios.load_scenario('case2'), controller=law, duration_s=duration_s,
        torque_limit='none', controller_gains=PD_GAINS,
        plant={**RIGID_BODY, **(window or WINDOW), 'excitation_amplitude_Nm': amplitude,
               'actuator_delay_steps': delay_steps})
