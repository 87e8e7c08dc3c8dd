"""The registry of the plant's non-idealities: one pipeline of named stages (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from non_ideal_pipelines import PERIOD_S, pipeline, run_torques

from rlv_plant import non_ideal
from rlv_plant.non_ideal.stage import PLACES
from rlv_plant.plant_parameters import PARAMETERS

EVERYTHING_OFF = {'torque_limit_mode': 'none'}


def test_the_stages_are_listed_place_by_place_and_own_their_rows_alone():
    places = [stage.acts_on for stage in non_ideal.STAGES]
    assert places == sorted(places, key=PLACES.index)
    assert len({stage.name for stage in non_ideal.STAGES}) == len(non_ideal.STAGES)
    owned = [row.name for stage in non_ideal.STAGES for row in stage.parameters]
    assert len(owned) == len(set(owned))
    table = [spec.name for spec in PARAMETERS]
    assert len(table) == len(set(table)) and set(owned) <= set(table)


def test_everything_off_is_no_stage_and_changes_no_bit():
    chain = pipeline(**EVERYTHING_OFF)
    assert chain.names == () and not chain.measures
    command = np.array([1.0e9, -math.pi, 5e-324])
    applied = chain.applied_torque(command, 0.0, PERIOD_S)
    assert applied.tobytes() == command.tobytes() and applied is not command
    attitude, rate = np.array([0.1, 0.2, 0.3]), np.array([-1.0, 0.0, 2.0])
    assert chain.measurement(attitude, rate) == (attitude, rate)
    assert chain.lost_torque_message(np.zeros(3)) is None


def test_the_lag_acts_on_the_command_before_the_limit():
    commands = np.tile([4.0e5, -4.0e5, 1.0e5], (30, 1))
    chain = pipeline(actuator_bandwidth_hz=2.0, torque_limit_Nm=[2.0e5] * 3)
    assert chain.names == ('actuator_lag', 'saturation')
    a = math.exp(-2.0 * math.pi * 2.0 * PERIOD_S)
    lagged, expected = np.zeros(3), []
    for u in commands:
        lagged = a * lagged + (1.0 - a) * u
        expected.append(np.clip(lagged, -2.0e5, 2.0e5))
    assert np.array_equal(run_torques(chain, commands), np.array(expected))


def test_a_value_a_stage_cannot_take_is_refused_by_name():
    with pytest.raises(ValueError, match='lower < 0 < upper'):
        pipeline(torque_limit_mode='symmetric', torque_limit_Nm=[0.0, 1.0, 1.0])
