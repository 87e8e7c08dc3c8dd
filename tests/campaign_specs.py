"""The short campaign spec the campaign tests of both tiers start from, and reading the
rows a campaign wrote."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import yaml

SHORT = {'name': 'short', 'base': 'case2', 'runs': 4, 'seed': 11, 'duration_s': 2.0,
         'dispersions': {'plant.inertia_error_scale': {'uniform': [-0.2, 0.4]},
                         'plant.initial_attitude_deg': {'normal': {'mean': [2, 1, 5],
                                                                   'std': [1, 0.5, 2]}},
                         'plant.torque_limit_Nm': {'uniform': [2.5e5, 3.5e5], 'shared': True}},
         'criteria': {'max_error_after_deg': {'after_s': 1.5, 'limit': 5.0}}}


def write_spec(tmp_path, name: str = 'spec', **changes) -> str:
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({**SHORT, **changes}))
    return str(path)


def campaign(*args, timeout=240, **kwargs):
    """``scripts/campaign.sh``'s command, as a process."""
    return subprocess.run([sys.executable, '-m', 'rlv_experiments.campaign', *args],
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, **kwargs)


def rows_of(out_dir) -> dict[int, dict]:
    rows_dir = os.path.join(out_dir, 'rows')
    rows = [json.load(open(os.path.join(rows_dir, n))) for n in sorted(os.listdir(rows_dir))]
    return {row['run']: row for row in rows}
