"""The industry baselines (NDI-PI, INDI) against their written equations, computed here.

The truth is ``rlv_controller/laws/ndi.py``'s docstring worked out in plain numpy: R(alpha,
beta) written out and inverted numerically, the second-order filters solved in closed form
(``test_law_equations.Filter``, not the law's transition matrices), the gyroscopic term by
``np.cross``, the nominal actuator's factor exp(-2 pi f T) and the limit by ``np.clip``. The
samples leave the command and rate limits alone and then exceed both, so the integral grows
and is held, and INDI's believed torque is clipped. No ROS.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rotational import nominal_inertia_matrix
from test_law_equations import TORQUE_FLOOR_NM, Filter, T, close, kinematics

from rlv_controller.laws import law_class, make_law
from rlv_controller.laws.ndi import INTEGRAL_POLE_FRACTION

J0 = nominal_inertia_matrix()

# (attitude (deg), body rate (rad/s), command (deg)) per sample.
SAMPLES = {
    # Near a still command: neither the corrective rate's limit nor the torque limit is
    # reached (a moving command's filtered derivative saturates these laws at once).
    'tracking': [((3.6, 1.3, 12.4), (0.0011, -0.0006, 0.0023), (3.8, 1.2, 12.6)),
                 ((3.601, 1.3005, 12.401), (0.0014, -0.0004, 0.002), (3.8, 1.2, 12.6)),
                 ((3.603, 1.3002, 12.403), (0.0019, -0.0003, 0.0024), (3.8, 1.2, 12.6)),
                 ((3.605, 1.2999, 12.404), (0.0022, -0.0001, 0.0026), (3.8, 1.2, 12.6))],
    # Far from the command: the corrective rate is limited, the torque saturates.
    'large_error': [((8.0, -2.0, 25.0), (0.01, 0.02, -0.01), (10.0, 0.0, 20.0)),
                    ((8.05, -1.9, 24.9), (0.25, -0.2, 0.3), (10.02, -0.03, 19.9)),
                    ((8.2, -2.1, 24.5), (0.3, -0.25, 0.35), (10.05, -0.05, 19.7))],
}
VARIANTS = {
    'ndi_pi': [{}, {'rate_command_limit_enabled': False, 'conditional_integration': False}],
    'indi': [{}, {'actuator_model_bandwidth_hz': 2.0, 'rate_command_limit_enabled': False}],
}


def truth(name, p, samples):
    """Per sample: (torque, diagnostics) from ndi.py's equations."""
    incremental = name == 'indi'
    limit = (np.asarray(p['rate_command_limit_radps'], dtype=float)
             if p['rate_command_limit_enabled'] else np.inf)
    u_max = p['torque_limit_Nm']
    for k, (attitude, rate, command) in enumerate(samples):
        if k == 0:
            command_filter = Filter(p['command_filter_natural_frequency_radps'],
                                    p['command_filter_damping'], command)
            rate_filter = Filter(p['rate_filter_natural_frequency_radps'],
                                 p['rate_filter_damping'], rate)
            integral = np.zeros(3)
            if incremental:
                wm, zm = (p['measurement_filter_natural_frequency_radps'],
                          p['measurement_filter_damping'])
                measured, believed = Filter(wm, zm, rate), Filter(wm, zm, np.zeros(3))
                actuator, previous = np.zeros(3), np.zeros(3)
        _, command_rate = command_filter.period(command)
        e1 = attitude - command
        R_inv = np.linalg.inv(kinematics(attitude[0], attitude[1]))
        corrective = R_inv @ (p['kp'] * e1 + p['ki'] * integral)
        clipped = bool(np.any(np.abs(corrective) > limit))
        omega_c = R_inv @ command_rate - np.clip(corrective, -limit, limit)
        x1, x2 = rate_filter.period(omega_c)
        e2 = rate - x1
        nu = x2 - p['rate_gain'] * e2
        if incremental:
            bandwidth = p['actuator_model_bandwidth_hz']
            a = math.exp(-2.0 * math.pi * bandwidth * T) if bandwidth > 0.0 else 0.0
            actuator = a * actuator + (1.0 - a) * previous
            u0_f, _ = believed.period(np.clip(actuator, -u_max, u_max))
            _, rate_derivative = measured.period(rate)
            torque = u0_f + J0 @ (nu - rate_derivative)
            previous = torque
        else:
            torque = np.cross(rate, J0 @ rate) + J0 @ nu
        theta = np.minimum(1.0, u_max / np.abs(torque))
        if not (clipped or (np.any(theta < 1.0) and p['conditional_integration'])):
            integral = integral + T * e1
        yield torque, dict(s1=e1, s2=e2, rate_error=e2, rate_command=omega_c,
                           filtered_rate_command=x1, command_rate=command_rate,
                           adaptive_estimates=integral, saturation_degree=theta), clipped


@pytest.mark.parametrize('case', sorted(SAMPLES))
@pytest.mark.parametrize('name,variant', [(name, index) for name, variants in VARIANTS.items()
                                          for index in range(len(variants))])
def test_step_matches_the_written_equations(name, variant, case):
    law = make_law(name, VARIANTS[name][variant], J0, T)
    p = dict(law.params)
    samples = [(np.radians(attitude), np.array(rate), np.radians(command))
               for attitude, rate, command in SAMPLES[case]]
    held = []
    for k, ((torque, expected, clipped), inputs) in enumerate(zip(truth(name, p, samples),
                                                                   samples)):
        output = law.step(*inputs)
        where = f'{name} {VARIANTS[name][variant]} {case} sample {k}'
        close(output.torque_Nm, torque, f'{where}: torque', floor=TORQUE_FLOOR_NM)
        for key, value in expected.items():
            close(output.diagnostics[key], value, f'{where}: {key}')
        held.append(clipped or bool(np.any(expected['saturation_degree'] < 1.0)))
    # The cases do what they are for: the integral moves (it enters the later torques) when
    # nothing limits, and the limits are reached in the large error.
    if case == 'tracking':
        assert not any(held) and np.all(np.abs(expected['adaptive_estimates']) > 1e-5)
    else:
        assert np.any(expected['saturation_degree'] < 1.0) and held[-1]
        assert np.all(np.abs(expected['command_rate']) > 1e-3)      # the feedforward enters


def test_the_default_gains_follow_the_bandwidth_rule():
    """kp, ki place the attitude loop's poles at CABFTSMC's lambda11 and a quarter of it; the
    rate gain is CABFTSMC's lambda21."""
    cabftsmc, ndi = law_class('cabftsmc').PARAMETERS, law_class('ndi_pi').PARAMETERS
    linear = np.array(cabftsmc['lambda11'].default)
    poles = np.array([np.sort(np.roots([1.0, kp, ki]).real) for kp, ki in
                      zip(ndi['kp'].default, ndi['ki'].default)])
    np.testing.assert_allclose(poles, -np.stack([linear, INTEGRAL_POLE_FRACTION * linear], 1),
                               rtol=1e-9)
    assert ndi['rate_gain'].default == cabftsmc['lambda21'].default


def test_indi_is_told_only_its_own_commands():
    """Two INDI laws fed the same samples give the same torques whatever the plant did: the
    law takes no applied torque (its believed torque is its own history)."""
    first, second = make_law('indi', {}, J0, T), make_law('indi', {}, J0, T)
    samples = [(np.radians(a), np.array(r), np.radians(c)) for a, r, c in SAMPLES['large_error']]
    for inputs in samples:
        assert np.array_equal(first.step(*inputs).torque_Nm, second.step(*inputs).torque_Nm)
