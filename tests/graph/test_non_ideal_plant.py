"""The plant's sensors and actuators through the graph, read back from the MCAP alone.

Each property is checked on the recording with the mcap_ros2 decoder (an independent
reader), against a truth computed here: the delayed measurement, the noise statistics, the
exact first-order lag, the actuator delay, the seeded torque drops.
"""

from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import yaml
from helpers import REPO_ROOT
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
PERIOD_S = 0.01


def fly(tmp_path, name: str, duration_s: float, **plant):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'name': name, 'duration_s': duration_s, 'plant': plant}))
    out = tmp_path / name
    result = subprocess.run([SIL, '--scenario', str(path), '--out', str(out), '--no-report'],
                            capture_output=True, text=True, timeout=300,
                            stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def series(out) -> dict[str, dict[int, np.ndarray]]:
    """topic -> stamp (ns) -> vector (a Vector3Stamped's vector, a WrenchStamped's torque)."""
    streams: dict[str, dict[int, np.ndarray]] = {}
    with open(out / 'bag' / 'bag_0.mcap', 'rb') as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for _, channel, _, message in reader.iter_decoded_messages():
            header = getattr(message, 'header', None)
            if header is None or not hasattr(message, 'wrench') and not hasattr(message,
                                                                                'vector'):
                continue
            stamp = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
            vector = message.wrench.torque if hasattr(message, 'wrench') else message.vector
            streams.setdefault(channel.topic, {})[stamp] = np.array([vector.x, vector.y,
                                                                     vector.z])
    return streams


def stacked(stream: dict[int, np.ndarray]) -> np.ndarray:
    return np.array([stream[stamp] for stamp in sorted(stream)])


def test_delayed_measurements_and_actuators_are_exact_steps_late(tmp_path):
    out = fly(tmp_path, 'delays', 2.0, measurement_delay_steps=3, actuator_delay_steps=2,
              torque_limit_mode='none')
    streams = series(out)
    for measured, truth in (('/rlv/attitude', '/rlv/truth/attitude'),
                            ('/rlv/body_rate', '/rlv/truth/body_rate')):
        m, t = stacked(streams[measured]), stacked(streams[truth])
        assert len(m) == len(t) == 201
        assert np.array_equal(m[3:], t[:-3]) and np.all(m[:3] == t[0]), measured
    commanded = stacked(streams['/rlv/torque_command'])
    applied = stacked(streams['/rlv/applied_torque'])
    assert np.array_equal(applied[2:], commanded[:-2]) and np.all(applied[:2] == 0.0)


def test_sensor_noise_has_its_statistics_and_the_lag_its_exact_gain(tmp_path):
    std_att_deg, std_rate_degps = 0.05, 0.2
    out = fly(tmp_path, 'noise_lag', 6.0, attitude_noise_std_deg=std_att_deg,
              body_rate_noise_std_degps=std_rate_degps, sensor_seed=11,
              actuator_bandwidth_hz=5.0, torque_limit_mode='none')
    streams = series(out)
    for measured, truth, std in (('/rlv/attitude', '/rlv/truth/attitude', std_att_deg),
                                 ('/rlv/body_rate', '/rlv/truth/body_rate', std_rate_degps)):
        error = np.degrees(stacked(streams[measured]) - stacked(streams[truth]))
        assert abs(error.std() / std - 1.0) < 0.1, (measured, error.std())
        assert np.all(np.abs(error.mean(axis=0)) < 4 * std / math.sqrt(len(error)))
    commanded = stacked(streams['/rlv/torque_command'])
    applied = stacked(streams['/rlv/applied_torque'])
    a = math.exp(-2.0 * math.pi * 5.0 * PERIOD_S)
    lagged, y = [], np.zeros(3)
    for u in commanded:
        y = a * y + (1.0 - a) * u
        lagged.append(y)
    np.testing.assert_allclose(applied, np.array(lagged), rtol=0, atol=1e-9)
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['recorded_equals_published']


def test_dropped_torques_are_counted_held_and_seeded(tmp_path):
    first = fly(tmp_path, 'drops', 2.0, torque_drop_probability=0.2, torque_drop_seed=4)
    again = fly(tmp_path, 'drops_again', 2.0, torque_drop_probability=0.2, torque_drop_seed=4)
    summaries = [json.loads((out / 'summary.json').read_text()) for out in (first, again)]
    drops = int(summaries[0]['plant_counters']['torque_drops'])
    assert 20 < drops < 70, drops          # 201 steps at p = 0.2
    assert summaries[0]['state_digest_sha256'] == summaries[1]['state_digest_sha256']
    applied = stacked(series(first)['/rlv/applied_torque'])
    held = int(np.sum(np.all(applied[1:] == applied[:-1], axis=1)))
    assert held >= drops, 'a dropped step holds the last torque'
    assert '/rlv/truth/attitude' not in series(first), 'no sensor model: no truth topics'
