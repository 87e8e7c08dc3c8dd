"""The plant's sensor and actuator models against independently computed truths (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from non_ideal_pipelines import PERIOD_S, pipeline, run_torques

from rlv_plant.non_ideal.actuator import MAX_EFFECTIVENESS, EffectivenessLoss
from rlv_plant.non_ideal.sensors import (
    ChannelErrors,
    MeasurementDelay,
    SensorErrors,
    quantize,
)


def truths(steps: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(steps, 3)) * 0.1, rng.normal(size=(steps, 3))


def measured(model, attitude, rate):
    """``model``: a measured-state stage (``apply``) or a pipeline (``measurement``)."""
    measure = getattr(model, 'measurement', None) or model.apply
    return [measure(a, r) for a, r in zip(attitude, rate)]


def test_everything_off_measures_the_truth_bit_for_bit():
    attitude, rate = truths(50)
    model = pipeline()
    assert not model.measures and not SensorErrors(ChannelErrors(), ChannelErrors(),
                                                   PERIOD_S, 0).active
    for (a, r), ta, tr in zip(measured(model, attitude, rate), attitude, rate):
        assert a.tobytes() == ta.tobytes() and r.tobytes() == tr.tobytes()


def test_a_delay_of_n_steps_carries_the_measurement_of_k_minus_n():
    attitude, rate = truths(30)
    model = pipeline(measurement_delay_steps=3, torque_limit_mode='none')
    assert model.names == ('measurement_delay',) and model.measures
    out = measured(model, attitude, rate)
    for k, (a, r) in enumerate(out):
        source = max(k - 3, 0)           # the first 3 steps carry the initial measurement
        assert np.array_equal(a, attitude[source]) and np.array_equal(r, rate[source]), k


def test_white_noise_has_its_standard_deviation_and_no_mean():
    steps = 20000
    attitude, rate = np.zeros((steps, 3)), np.zeros((steps, 3))
    std_att, std_rate = math.radians(0.05), math.radians(0.2)
    model = SensorErrors(ChannelErrors(noise_std=std_att), ChannelErrors(noise_std=std_rate),
                         PERIOD_S, 42)
    out = measured(model, attitude, rate)
    errors_att = np.array([a for a, _ in out])
    errors_rate = np.array([r for _, r in out])
    np.testing.assert_allclose(errors_att.std(axis=0), std_att, rtol=0.03)
    np.testing.assert_allclose(errors_rate.std(axis=0), std_rate, rtol=0.03)
    assert np.all(np.abs(errors_att.mean(axis=0)) < 4 * std_att / math.sqrt(steps))
    again = measured(SensorErrors(ChannelErrors(noise_std=std_att),
                                  ChannelErrors(noise_std=std_rate), PERIOD_S, 42),
                     attitude, rate)
    assert all(np.array_equal(a, b) for (a, _), (b, _) in zip(out, again)), 'seeded'


def test_bias_random_walk_and_quantization():
    steps = 4000
    walk = 1e-3                        # rad/sqrt(s)
    model = SensorErrors(ChannelErrors(bias=[0.01, -0.02, 0.0], bias_walk_per_sqrt_s=walk),
                         ChannelErrors(quantum=0.5), PERIOD_S, 5)
    rate_truth = np.tile([0.26, -0.74, 1.1], (steps, 1))
    out = measured(model, np.zeros((steps, 3)), rate_truth)
    drift = np.array([a for a, _ in out]) - [0.01, -0.02, 0.0]
    # A Wiener process: increments of variance walk^2 T per step, independent.
    increments = np.diff(drift, axis=0)
    np.testing.assert_allclose(increments.std(axis=0), walk * math.sqrt(PERIOD_S), rtol=0.05)
    assert np.allclose(out[0][1], [0.5, -0.5, 1.0]) and np.allclose(quantize(
        np.array([0.26, 0.24, -0.76]), np.array([0.5, 0.5, 0.0])), [0.5, 0.0, -0.76])


def test_the_errors_are_measured_first_then_delayed():
    attitude, rate = truths(40, seed=2)
    model = pipeline(attitude_noise_std_deg=0.05, body_rate_quantum_degps=0.1,
                     measurement_delay_steps=2, sensor_seed=8, torque_limit_mode='none')
    assert model.names == ('sensor_errors', 'measurement_delay')
    errors = SensorErrors(ChannelErrors(noise_std=np.radians([0.05] * 3)),
                          ChannelErrors(quantum=np.radians([0.1] * 3)), PERIOD_S, 8)
    expected = measured(errors, attitude, rate)
    expected = [expected[0]] * 2 + expected[:-2]
    for (a, r), (ea, er) in zip(measured(model, attitude, rate), expected):
        assert a.tobytes() == ea.tobytes() and r.tobytes() == er.tobytes()
    delay = MeasurementDelay(1)
    assert np.array_equal(delay.apply(attitude[0], rate[0])[0], attitude[0])
    with pytest.raises(ValueError, match='whole number of steps'):
        MeasurementDelay(-1)


def first_order_truth(commands: np.ndarray, bandwidth_hz: float) -> np.ndarray:
    """y_k = a y_{k-1} + (1 - a) u_k, a = exp(-2 pi f T): the exact response of
    1 / (1 + s / (2 pi f)) to u_k held over [t_k, t_{k+1}], read at t_{k+1}."""
    a = math.exp(-2.0 * math.pi * bandwidth_hz * PERIOD_S)
    out, y = [], np.zeros(3)
    for u in commands:
        y = a * y + (1.0 - a) * u
        out.append(y)
    return np.array(out)


def test_the_lag_is_the_exact_discretisation_of_a_first_order_actuator():
    commands = np.random.default_rng(3).normal(size=(300, 3)) * 1e5
    applied = run_torques(pipeline(actuator_bandwidth_hz=5.0, torque_limit_mode='none'),
                          commands)
    np.testing.assert_allclose(applied, first_order_truth(commands, 5.0), rtol=1e-12, atol=1e-9)
    # A step input reaches 1 - exp(-2 pi f t) of its value (the continuous response).
    step = run_torques(pipeline(actuator_bandwidth_hz=5.0), np.ones((100, 3)))
    t_after = np.arange(1, 101) * PERIOD_S
    np.testing.assert_allclose(step[:, 0], 1.0 - np.exp(-2.0 * math.pi * 5.0 * t_after),
                               rtol=1e-12)


def test_a_delay_of_n_steps_applies_the_command_of_k_minus_n():
    commands = np.arange(60, dtype=float).reshape(20, 3)
    applied = run_torques(pipeline(actuator_delay_steps=2), commands)
    assert np.array_equal(applied[:2], np.zeros((2, 3)))
    assert np.array_equal(applied[2:], commands[:-2])


def test_everything_off_is_saturation_then_slew_as_before():
    commands = np.random.default_rng(9).normal(size=(200, 3)) * 4e5
    chain = pipeline(torque_rate_limit_Nmps=2e6)        # the default limit: 3e5 N m
    assert chain.names == ('saturation', 'slew_limit')
    applied = run_torques(chain, commands)
    previous, expected = np.zeros(3), []
    for u in commands:
        target = np.clip(u, -3e5, 3e5)
        previous = previous + np.clip(target - previous, -2e6 * PERIOD_S, 2e6 * PERIOD_S)
        expected.append(previous)
    assert np.array_equal(applied, np.array(expected))


def test_quantization_effectiveness_loss_and_a_stuck_axis():
    commands = np.tile([1234.0, -2000.0, 777.0], (10, 1))
    chain = pipeline(actuator_quantum_Nm=[100.0, 0.0, 0.0],
                     actuator_effectiveness=[1.0, 0.5, 1.0],
                     actuator_effectiveness_time_s=[1e5, 0.05, 1e5],
                     actuator_stuck_time_s=[-1.0, -1.0, 0.03])
    assert chain.names == ('saturation', 'actuator_quantization', 'effectiveness_loss',
                           'stuck_axis')
    commands[3:, 2] = 5000.0           # the yaw command changes after the axis is stuck
    applied = run_torques(chain, commands)
    assert np.all(applied[:, 0] == 1200.0)
    assert np.all(applied[:5, 1] == -2000.0) and np.all(applied[5:, 1] == -1000.0)
    assert np.all(applied[:, 2] == 777.0), 'held from 0.03 s on'
    with pytest.raises(ValueError, match='effectiveness'):
        EffectivenessLoss(MAX_EFFECTIVENESS * 1.01, 0.0)
    stronger = run_torques(pipeline(actuator_effectiveness=[2.5, 1.0, MAX_EFFECTIVENESS],
                                    torque_limit_mode='none'), commands[:2])
    assert np.array_equal(stronger, commands[:2] * [2.5, 1.0, MAX_EFFECTIVENESS])
    # A factor of 1 changes no bit: the default loss "from t = 0" is no stage.
    assert 'effectiveness_loss' not in pipeline().names
    assert not EffectivenessLoss([1.0] * 3, [0.0] * 3).active
