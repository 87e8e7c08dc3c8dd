"""The plant's sensor and actuator models against independently computed truths (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rlv_plant.actuators import ActuatorChain
from rlv_plant.injections import TorqueLimit, TorqueRateLimit
from rlv_plant.sensors import ChannelErrors, SensorModel, quantize

pytestmark = pytest.mark.unit     # no ROS graph, no rclpy: scripts/test.sh -m unit

PERIOD_S = 0.01


def truths(steps: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(steps, 3)) * 0.1, rng.normal(size=(steps, 3))


def measured(model: SensorModel, attitude, rate):
    return [model.measure(a, r) for a, r in zip(attitude, rate)]


def test_everything_off_measures_the_truth_bit_for_bit():
    attitude, rate = truths(50)
    model = SensorModel(ChannelErrors(), ChannelErrors(), 0, PERIOD_S, 0)
    assert not model.active
    for (a, r), ta, tr in zip(measured(model, attitude, rate), attitude, rate):
        assert a.tobytes() == ta.tobytes() and r.tobytes() == tr.tobytes()


def test_a_delay_of_n_steps_carries_the_measurement_of_k_minus_n():
    attitude, rate = truths(30)
    model = SensorModel(ChannelErrors(), ChannelErrors(), 3, PERIOD_S, 0)
    out = measured(model, attitude, rate)
    for k, (a, r) in enumerate(out):
        source = max(k - 3, 0)           # the first 3 steps carry the initial measurement
        assert np.array_equal(a, attitude[source]) and np.array_equal(r, rate[source]), k


def test_white_noise_has_its_standard_deviation_and_no_mean():
    steps = 20000
    attitude, rate = np.zeros((steps, 3)), np.zeros((steps, 3))
    std_att, std_rate = math.radians(0.05), math.radians(0.2)
    model = SensorModel(ChannelErrors(noise_std=std_att), ChannelErrors(noise_std=std_rate),
                        0, PERIOD_S, 42)
    out = measured(model, attitude, rate)
    errors_att = np.array([a for a, _ in out])
    errors_rate = np.array([r for _, r in out])
    np.testing.assert_allclose(errors_att.std(axis=0), std_att, rtol=0.03)
    np.testing.assert_allclose(errors_rate.std(axis=0), std_rate, rtol=0.03)
    assert np.all(np.abs(errors_att.mean(axis=0)) < 4 * std_att / math.sqrt(steps))
    again = measured(SensorModel(ChannelErrors(noise_std=std_att),
                                 ChannelErrors(noise_std=std_rate), 0, PERIOD_S, 42),
                     attitude, rate)
    assert all(np.array_equal(a, b) for (a, _), (b, _) in zip(out, again)), 'seeded'


def test_bias_random_walk_and_quantization():
    steps = 4000
    walk = 1e-3                        # rad/sqrt(s)
    model = SensorModel(ChannelErrors(bias=[0.01, -0.02, 0.0], bias_walk_per_sqrt_s=walk),
                        ChannelErrors(quantum=0.5), 0, PERIOD_S, 5)
    rate_truth = np.tile([0.26, -0.74, 1.1], (steps, 1))
    out = measured(model, np.zeros((steps, 3)), rate_truth)
    drift = np.array([a for a, _ in out]) - [0.01, -0.02, 0.0]
    # A Wiener process: increments of variance walk^2 T per step, independent.
    increments = np.diff(drift, axis=0)
    np.testing.assert_allclose(increments.std(axis=0), walk * math.sqrt(PERIOD_S), rtol=0.05)
    assert np.allclose(out[0][1], [0.5, -0.5, 1.0]) and np.allclose(quantize(
        np.array([0.26, 0.24, -0.76]), np.array([0.5, 0.5, 0.0])), [0.5, 0.0, -0.76])


def first_order_truth(commands: np.ndarray, bandwidth_hz: float) -> np.ndarray:
    """y_k = a y_{k-1} + (1 - a) u_k, a = exp(-2 pi f T): the exact response of
    1 / (1 + s / (2 pi f)) to u_k held over [t_k, t_{k+1}], read at t_{k+1}."""
    a = math.exp(-2.0 * math.pi * bandwidth_hz * PERIOD_S)
    out, y = [], np.zeros(3)
    for u in commands:
        y = a * y + (1.0 - a) * u
        out.append(y)
    return np.array(out)


def run_chain(chain: ActuatorChain, commands) -> np.ndarray:
    return np.array([chain.apply(u, k * PERIOD_S, PERIOD_S) for k, u in enumerate(commands)])


def test_the_lag_is_the_exact_discretisation_of_a_first_order_actuator():
    commands = np.random.default_rng(3).normal(size=(300, 3)) * 1e5
    applied = run_chain(ActuatorChain(bandwidth_hz=5.0), commands)
    np.testing.assert_allclose(applied, first_order_truth(commands, 5.0), rtol=1e-12, atol=1e-9)
    # A step input reaches 1 - exp(-2 pi f t) of its value (the continuous response).
    step = run_chain(ActuatorChain(bandwidth_hz=5.0), np.ones((100, 3)))
    t_after = np.arange(1, 101) * PERIOD_S
    np.testing.assert_allclose(step[:, 0], 1.0 - np.exp(-2.0 * math.pi * 5.0 * t_after),
                               rtol=1e-12)


def test_a_delay_of_n_steps_applies_the_command_of_k_minus_n():
    commands = np.arange(60, dtype=float).reshape(20, 3)
    applied = run_chain(ActuatorChain(delay_steps=2), commands)
    assert np.array_equal(applied[:2], np.zeros((2, 3)))
    assert np.array_equal(applied[2:], commands[:-2])


def test_everything_off_is_saturation_then_slew_as_before():
    commands = np.random.default_rng(9).normal(size=(200, 3)) * 4e5
    limit, rate = TorqueLimit.symmetric(3e5), TorqueRateLimit(2e6)
    applied = run_chain(ActuatorChain(limit, rate), commands)
    previous, expected = np.zeros(3), []
    for u in commands:
        target = np.clip(u, -3e5, 3e5)
        previous = previous + np.clip(target - previous, -2e6 * PERIOD_S, 2e6 * PERIOD_S)
        expected.append(previous)
    assert np.array_equal(applied, np.array(expected))


def test_quantization_effectiveness_loss_and_a_stuck_axis():
    commands = np.tile([1234.0, -2000.0, 777.0], (10, 1))
    chain = ActuatorChain(quantum_Nm=[100.0, 0.0, 0.0], effectiveness=[1.0, 0.5, 1.0],
                          effectiveness_time_s=[math.inf, 0.05, math.inf],
                          stuck_time_s=[math.inf, math.inf, 0.03])
    commands[3:, 2] = 5000.0           # the yaw command changes after the axis is stuck
    applied = run_chain(chain, commands)
    assert np.all(applied[:, 0] == 1200.0)
    assert np.all(applied[:5, 1] == -2000.0) and np.all(applied[5:, 1] == -1000.0)
    assert np.all(applied[:, 2] == 777.0), 'held from 0.03 s on'
    with pytest.raises(ValueError, match='effectiveness'):
        ActuatorChain(effectiveness=1.5)
