"""The laws' presets (issue 25): ``bench`` (as shipped) and ``paper`` (every addition of
the bench off), chosen by the scenario key ``preset``, ``scripts/sil.sh --preset`` and a
campaign spec; docs/design.md's table is the laws' own ``ADDITIONS``."""

from __future__ import annotations

import json
import os
import subprocess

import yaml
from helpers import REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def test_sil_flies_the_paper_preset_and_the_run_says_so(tmp_path):
    runs = {}
    for preset in ('bench', 'paper'):
        out = tmp_path / preset
        result = subprocess.run([SIL, '--engine', 'direct', '--no-report', '--duration', '3',
                                 '--preset', preset, '--out', str(out)], capture_output=True,
                                text=True, timeout=300, stdin=subprocess.DEVNULL)
        assert result.returncode == 0, result.stdout + result.stderr
        with open(out / 'summary.json', encoding='utf-8') as handle:
            runs[preset] = json.load(handle)
        with open(out / 'settings.json', encoding='utf-8') as handle:
            assert json.load(handle)['preset'] == preset
    assert runs['paper']['preset'] == 'paper' and runs['bench']['preset'] == 'bench'
    assert runs['paper']['state_digest_sha256'] != runs['bench']['state_digest_sha256']
    with open(tmp_path / 'paper' / 'params' / 'controller.yaml', encoding='utf-8') as handle:
        flown = yaml.safe_load(handle)
    values = next(iter(flown.values()))['ros__parameters']
    assert values['inv_theta_gated'] is False and values['switching_boundary_s1'] == 0.0
