"""The industry baselines (ndi_pi, indi; docs/baselines.md) fly Case 2 through the graph.

Each law through the four-process graph with the reference torque limit: the run completes,
the limit is applied (the command exceeds it, the applied torque does not), the vehicle
tracks (ndi_pi outside the manoeuvres only), and the direct engine (the law's compiled
kernel) gives the graph's state digest.
12 s: the saturated transient, the settling and the first half of the bank reversal.
"""

from __future__ import annotations

import os
import subprocess

import pytest
from direct_runs import summary_of
from helpers import REPO_ROOT

from rlv_common.reference_vehicle import TORQUE_LIMIT_NM

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')
DURATION_S = 12.0


def sil(domain_id, *args) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([SIL, '--no-report', '--duration', str(DURATION_S), *args],
                          capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL,
                          env=env)


@pytest.mark.parametrize('law', ['ndi_pi', 'indi'])
def test_the_baseline_tracks_case_2_through_the_graph_with_the_direct_digest(
        tmp_path, domain_id, law):
    graph = sil(domain_id, '--controller', law, '--out', str(tmp_path / 'graph'))
    assert graph.returncode == 0, graph.stdout + graph.stderr
    direct = sil(domain_id, '--controller', law, '--engine', 'direct',
                 '--out', str(tmp_path / 'direct'))
    assert direct.returncode == 0, direct.stdout + direct.stderr
    graph_summary, direct_summary = summary_of(tmp_path / 'graph'), summary_of(tmp_path /
                                                                               'direct')
    assert graph_summary['controller'] == law and graph_summary['engine'] == 'graph'
    assert direct_summary['state_digest_sha256'] == graph_summary['state_digest_sha256']
    assert direct_summary['metrics'] == graph_summary['metrics']
    metrics = graph_summary['metrics']
    torque = metrics['torque'].values()
    assert max(axis['peak_command_Nm'] for axis in torque) > TORQUE_LIMIT_NM
    assert max(axis['peak_applied_Nm'] for axis in torque) <= TORQUE_LIMIT_NM
    assert sum(axis['time_in_saturation_s'] for axis in torque) > 0.1
    # Tracking: |e| < 0.5 deg after 8 s outside the manoeuvres; inside the bank reversal
    # ndi_pi reaches 0.56 deg (docs/baselines.md: the PI at CABFTSMC's linear bandwidth).
    assert metrics['tracking']['ok_outside_maneuvers'], metrics['channels']
    assert metrics['tracking']['ok_everywhere'] or law == 'ndi_pi', metrics['channels']
    assert all(channel['max_abs_error_after_8s_deg'] < 0.6
               for channel in metrics['channels'].values()), metrics['channels']
    assert metrics['channels']['alpha']['settling_time_s'] < 3.0
