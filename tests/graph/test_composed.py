"""sil.sh --composed: the four nodes in one process record what the four processes record."""

from __future__ import annotations

import json
import os
import subprocess

from helpers import REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def test_composed_run_records_the_same_states_as_the_process_graph(tmp_path):
    runs = {name: subprocess.Popen([SIL, '--duration', '3', '--out', str(tmp_path / name),
                                    '--no-report', *args], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
            for name, args in (('processes', []), ('composed', ['--composed']))}
    summaries = {}
    for name, process in runs.items():
        stdout, stderr = process.communicate(timeout=300)
        assert process.returncode == 0, stdout + stderr
        summaries[name] = json.loads((tmp_path / name / 'summary.json').read_text())
    assert (tmp_path / 'composed' / 'logs' / 'composed.log').exists()
    assert summaries['composed']['metrics']['samples'] == 301
    assert (summaries['composed']['state_digest_sha256']
            == summaries['processes']['state_digest_sha256'])


def test_composed_refuses_a_guidance_replay_with_one_line(tmp_path):
    result = subprocess.run([SIL, '--composed', '--guidance-replay', str(tmp_path),
                             '--out', str(tmp_path / 'run')], capture_output=True, text=True,
                            stdin=subprocess.DEVNULL, timeout=120)
    assert result.returncode == 2
    assert '--composed runs the guidance node' in result.stderr
