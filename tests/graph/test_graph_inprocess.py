"""The node objects of the graph in one process, under an in-process executor."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import every_step_has_a_torque_or_a_miss

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM
from rlv_sil.composed import run_graph


def law(name: str) -> dict:
    """The controller's parameters for law ``name``: its defaults are its tuned gains."""
    return {'controller': name}


CASES = {
    # law, plant torque limit mode
    'abftsmc_unlimited': ('abftsmc', {'torque_limit_mode': 'none'}),
    'cabftsmc_limited': ('cabftsmc', {'torque_limit_mode': 'symmetric',
                                      'torque_limit_Nm': [TORQUE_LIMIT_NM] * 3}),
    'bosmc_unlimited': ('bosmc', {'torque_limit_mode': 'none'}),
}


@pytest.mark.parametrize('case', sorted(CASES))
def test_graph_tracks_guidance_in_process(domain_id, case):
    name, limit = CASES[case]
    plant, data = run_graph(domain_id, plant={'duration_s': 9.0, **limit},
                            controller=law(name))
    assert plant.exit_code == 0, plant.counters
    time_s, attitude, command, torque, applied = data.aligned()
    assert time_s.size == 901, 'every step of the 9 s run reached the probe'
    error_deg = np.degrees(np.abs(attitude - command))
    late = time_s >= 8.0
    assert error_deg[late].max() < 0.5, f'|error| after 8 s: {error_deg[late].max(axis=0)}'
    assert error_deg[0].max() > 5.0, 'the run starts far from the command'
    if limit['torque_limit_mode'] == 'symmetric':
        assert np.abs(applied).max() <= TORQUE_LIMIT_NM + 1e-6


def test_lockstep_runs_are_identical(domain_id):
    runs = []
    for _ in range(2):
        _, data = run_graph(domain_id, plant={'duration_s': 2.0},
                            controller=law('cabftsmc'))
        runs.append(data.aligned())
    for first, second in zip(*runs):
        assert first.tobytes() == second.tobytes()


def test_commands_sent_ahead_leave_the_run_unchanged(domain_id):
    """Lever 3: an open-loop replay ahead of the state changes no recorded value; a wrong
    guidance rate only sends useless stamps (the command of each clock still goes out)."""
    runs = {}
    for lead, rate_hz, duration_s in ((0, 100.0, 1.0), (3, 100.0, 1.0), (2, 30.0, 1.0),
                                      (4, 100.0, 0.5)):
        _, data = run_graph(domain_id, plant={'duration_s': 1.0}, guidance={
            'command_lead_steps': lead, 'control_rate_hz': rate_hz, 'duration_s': duration_s})
        runs[lead] = data
    final_ns = 100 * 10_000_000
    assert sorted(runs[0].command) == sorted(runs[3].command)    # none past the last step
    assert max(runs[3].command) == final_ns
    for lead in (3, 2, 4):      # 4: told a shorter run, it stops sending ahead; no harm
        for first, second in zip(runs[0].aligned(), runs[lead].aligned()):
            assert first.shape[0] == 101 and first.tobytes() == second.tobytes()


def test_startup_fails_clearly_without_peers(ros_context):
    from rclpy.executors import SingleThreadedExecutor

    from rlv_plant.plant_node import PlantNode
    from rlv_sil.composed import overrides
    plant = PlantNode(context=ros_context, parameter_overrides=overrides(
        {'startup_timeout_s': 0.5}))
    try:
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(plant)
        for _ in range(100):
            if plant.finished:
                break
            executor.spin_once(timeout_sec=0.05)
        assert plant.finished and plant.exit_code == 1
        assert plant.status_values()['steps'] == 0
    finally:
        plant.destroy_node()


@pytest.mark.timing
def test_realtime_mode_paces_and_counts(domain_id, tmp_path, monkeypatch):
    from rlv_common import status_file
    monkeypatch.setenv(status_file.STATUS_DIR_ENV, str(tmp_path))
    plant, data = run_graph(domain_id, plant={'duration_s': 1.0, 'mode': 'realtime',
                                              'realtime_factor': 2.0},
                            controller=law('cabftsmc'))
    assert plant.exit_code == 0
    assert plant.counters['steps'] == 101
    # Paced: 1 s simulated at 2x real time cannot step in under 0.5 s (start-up excluded).
    final = status_file.read(str(tmp_path), 'plant')
    assert final['state'] == 'finished' and float(final['stepping_wall_s']) >= 0.5
    assert every_step_has_a_torque_or_a_miss(plant.counters)
    assert len(data.applied_torque) == 101


def test_plant_ends_the_run_on_a_validity_limit_with_a_reason(domain_id):
    """A yaw disturbance the limited actuators cannot hold drives beta to the limit."""
    plant, data = run_graph(domain_id, plant={
        'duration_s': 20.0, 'torque_limit_mode': 'symmetric', 'torque_limit_Nm': [1.0e3] * 3,
        'disturbance_model': 'constant', 'disturbance_constant_Nm': [0.0, 0.0, 5.0e6]},
        controller=law('cabftsmc'))
    assert plant.finished and plant.exit_code == 1
    assert plant.end_reason.startswith('plant state invalid at t=')
    assert 'sideslip' in plant.end_reason or 'flight-path' in plant.end_reason
    stopped_at = plant.step * plant.period_s
    assert stopped_at < 20.0
    # Nothing after the invalid state was published: the last recorded state is valid.
    time_s, attitude, *_ = data.aligned()
    assert np.all(np.isfinite(attitude)) and time_s[-1] <= stopped_at + 1e-9
    assert np.degrees(np.abs(attitude[:, 1])).max() < 80.0
