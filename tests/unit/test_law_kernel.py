"""The laws' compiled step is their pure step, bit for bit (issue 26).

``rlv_controller.laws.law_kernel`` is pure Python on floats; ``law_kernel_numba`` compiles
the same source. Each law, with its shipped gains and with every switchable branch turned
the other way, is fed the same random closed-loop-like samples on both paths: every
output value of every step must be the same float. No ROS.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rotational import nominal_inertia_matrix

from rlv_controller.laws import law_class, make_law

pytest.importorskip('numba')

J0 = nominal_inertia_matrix()
CASES = {
    'cabftsmc': [{}, {'rate_command_limit_enabled': False, 'conditional_integration': False,
                      'inv_theta_bound_enabled': True, 'inv_theta_max': 1.05,
                      'switching_boundary_s1': 0.0, 'torque_limit_Nm': 5e4}],
    'abftsmc': [{}, {'switching_boundary_s1': 0.0, 'switching_boundary_s2': 0.0,
                     'rate_command_limit_enabled': True, 'conditional_integration': True,
                     'torque_limit_Nm': 1e5, 'rho2_initial': 0.3}],
    'bosmc': [{}, {'eta1': [0.0, 0.02, 0.05], 'c2': 4.0}],
    'ndi_pi': [{}, {'rate_command_limit_enabled': False, 'conditional_integration': False,
                    'torque_limit_Nm': 5e4}],
    'indi': [{}, {'actuator_model_bandwidth_hz': 2.0, 'rate_command_limit_enabled': False,
                  'torque_limit_Nm': 5e4}],
}
# The paper preset: every addition off (the seed's Levant differentiator, beta_hat rising
# whenever |e2| > delta4 and never leaking), the CABFTSMC one with a limit it hits.
CASES['cabftsmc'].append({**law_class('cabftsmc').preset_gains('paper'), 'torque_limit_Nm': 5e4})
CASES['abftsmc'].append(law_class('abftsmc').preset_gains('paper'))


def samples(seed: int, count: int):
    """A random walk of attitudes and rates around a moving command, with some exact
    zeros (sign and sig at 0) and large errors (saturation, limits)."""
    rng = np.random.default_rng(seed)
    attitude = np.radians([3.0, 0.5, 10.0])
    for step in range(count):
        command = np.radians([3.0 + 0.5 * math.sin(0.3 * step), 0.0, 10.0 + 0.02 * step])
        attitude = attitude + rng.normal(0.0, 0.002, 3)
        rate = rng.normal(0.0, 0.05 if step % 50 else 0.5, 3)
        if step % 97 == 0:
            attitude = command.copy()        # e1 exactly 0
        yield attitude, rate, command


@pytest.mark.parametrize('name,case', [(name, index) for name, cases in CASES.items()
                                       for index in range(len(cases))])
def test_the_compiled_step_is_the_pure_step_bit_for_bit(name, case):
    gains = CASES[name][case]
    pure = make_law(name, gains, J0, 0.01)
    compiled = make_law(name, gains, J0, 0.01, kernel='compiled')
    assert (pure.kernel, compiled.kernel) == ('python', 'compiled')
    differing = 0
    outputs = []
    for attitude, rate, command in samples(case + 11, 1500):
        expected = pure.step_values(attitude, rate, command)
        got = compiled.step_values(attitude, rate, command)
        differing += expected != got
        outputs.append(expected)
    assert differing == 0
    outputs = np.array(outputs)
    assert np.all(np.isfinite(outputs))
    assert np.ptp(outputs[:, 0]) > 0.0          # the torque moved: the loop did work
    compiled.reset()
    pure.reset()
    first = next(samples(case + 11, 1))
    assert compiled.step_values(*first) == pure.step_values(*first) == outputs[0].tolist()


@pytest.mark.parametrize('kernel', ['python', 'compiled'])
def test_a_nan_input_gives_a_nan_torque_for_the_plant_to_reject(kernel):
    law = make_law('cabftsmc', {}, J0, 0.01, kernel=kernel)
    law.step_values([0.05, 0.0, 0.2], [0.0, 0.0, 0.0], [0.05, 0.0, 0.2])
    torque = law.step_values([math.nan, 0.0, 0.2], [0.0, 0.0, 0.0], [0.05, 0.0, 0.2])[:3]
    assert any(math.isnan(value) for value in torque)


def test_an_unknown_kernel_is_refused_with_its_name():
    with pytest.raises(ValueError, match="law kernel 'fortran'"):
        make_law('cabftsmc', {}, J0, 0.01, kernel='fortran')
