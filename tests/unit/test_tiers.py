"""The tiers hold: the unit tier's guard fails a test that loads rclpy, and every test sits
in the tier its folder says (tests/conftest.py marks them)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest
from helpers import REPO_ROOT

UNIT_CONFTEST = os.path.join(REPO_ROOT, 'tests', 'unit', 'conftest.py')
PROBES = {
    'test_imports_rclpy.py': 'def test_it():\n    import rclpy  # noqa: F401\n',
    'test_loads_rclpy_by_hand.py': ('import sys\n\n\ndef test_it():\n'
                                    '    sys.modules["rclpy"] = sys\n'),
    'test_pure.py': 'import math\n\n\ndef test_it():\n    assert math.isclose(1.0, 1.0)\n',
}


def run_guarded(tmp_path, probe: str) -> subprocess.CompletedProcess:
    unit = tmp_path / 'unit'
    unit.mkdir(exist_ok=True)
    shutil.copy(UNIT_CONFTEST, unit / 'conftest.py')
    (unit / probe).write_text(PROBES[probe])
    return subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           '-p', 'no:rlv_sil', str(unit / probe)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize('probe', ['test_imports_rclpy.py', 'test_loads_rclpy_by_hand.py'])
def test_the_guard_fails_a_test_that_loads_rclpy(tmp_path, probe):
    result = run_guarded(tmp_path, probe)
    assert result.returncode == 1, result.stdout
    assert 'the unit tier imports no rclpy' in result.stdout


def test_the_guard_lets_a_pure_test_pass(tmp_path):
    result = run_guarded(tmp_path, 'test_pure.py')
    assert result.returncode == 0, result.stdout + result.stderr


def test_each_test_is_marked_by_its_folder(request):
    for item in request.session.items:
        folder = os.path.relpath(str(item.path), os.path.join(REPO_ROOT, 'tests')).split(
            os.sep)[0]
        assert folder in ('unit', 'graph') and folder in item.keywords, item.nodeid
