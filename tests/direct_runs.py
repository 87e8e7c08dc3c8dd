"""Scenarios for the direct engine's tests in both tiers: every plant feature at once, a
scenario file written from a shipped one, a direct run, a run's summary."""

from __future__ import annotations

import json
import os

import yaml

from rlv_sil import engines
from rlv_sil import scenario as scenarios

# Every plant feature that changes the numbers, at once (a plant feature added later
# belongs here too: the two engines must stay equal).
DISPERSED_PLANT = {
    'inertia_error_scale': 0.35,
    'inertia_perturbation': [0.02, -0.03, 0.01, -0.03, 0.04, 0.01],
    'initial_body_rate_degps': [1.5, -0.8, 0.6],
    'initial_attitude_deg': [3.0, 0.5, 4.0],
    'disturbance_model': 'band_limited_random', 'disturbance_random_std_Nm': 4.0e4,
    'disturbance_random_bandwidth_hz': 3.0, 'disturbance_random_seed': 11,
    'torque_limit_mode': 'asymmetric', 'torque_limit_Nm': [2.5e5, 2.8e5, 2.6e5],
    'torque_limit_lower_Nm': [-2.2e5, -3.0e5, -2.4e5],
    'torque_rate_limit_Nmps': 4.0e6,
    'attitude_noise_std_deg': 0.02, 'body_rate_noise_std_degps': 0.05,
    'attitude_bias_deg': [0.01, -0.02, 0.0], 'body_rate_bias_walk_degps_per_sqrt_s': 0.01,
    'attitude_quantum_deg': 0.001, 'measurement_delay_steps': 1, 'sensor_seed': 5,
    'actuator_delay_steps': 1, 'actuator_bandwidth_hz': 12.0, 'actuator_quantum_Nm': 50.0,
    'actuator_effectiveness': [1.0, 0.7, 1.0], 'actuator_effectiveness_time_s': 1.0,
    'torque_drop_probability': 0.05, 'torque_drop_seed': 3,
    'actuator_stuck_time_s': [100.0, 100.0, 1.2],
    'excitation_signal': 'multisine', 'excitation_amplitude_Nm': [5.0e3, 3.0e3, 4.0e3],
    'excitation_start_s': 0.0, 'excitation_duration_s': 1.5, 'excitation_period_s': 0.5,
    'excitation_min_hz': 2.0, 'excitation_max_hz': 40.0,
    'aero_lift_scale': 1.08, 'aero_drag_scale': 0.93, 'aero_side_force_scale': 1.05,
}


def write_scenario(directory, name: str, base: str = 'case2', **keys) -> str:
    source = scenarios.load_scenario(base).source
    with open(source, encoding='utf-8') as handle:
        document = yaml.safe_load(handle) or {}
    document.update(name=name, **keys)
    path = os.path.join(str(directory), f'{name}.yaml')
    with open(path, 'w', encoding='utf-8') as handle:
        yaml.safe_dump(document, handle)
    return path


def summary_of(run_dir) -> dict:
    with open(os.path.join(str(run_dir), 'summary.json'), encoding='utf-8') as handle:
        return json.load(handle)



def fly_direct(scenario_path: str, run_dir: str, **options):
    return engines.fly_scenario(scenarios.load_scenario(scenario_path), run_dir,
                                engine=engines.DIRECT, report=False, **options)
