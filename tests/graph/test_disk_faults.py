"""Disk faults while recording: a file-size limit (ulimit -f) and a full disk (ENOSPC).

Each ends the run with one line naming the recorder and the bag file; the plant stops by
its policy (abort); the bag up to that point reads with --recover.
"""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest
from helpers import REPO_ROOT

SIL = os.path.join(REPO_ROOT, 'scripts', 'sil.sh')


def fly(out, prefix: str = '', extra: str = '', timeout: int = 240) -> subprocess.CompletedProcess:
    command = f'{prefix}exec "{SIL}" --duration 20 --out "{out}" --no-report{extra}'
    return subprocess.run(['bash', '-c', command], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def assert_failed_on_the_disk(result, out, error_text: str) -> None:
    from rlv_recording.run_layout import RunDataError, find_mcap

    from rlv_analysis.run_data import load_series
    assert result.returncode == 1, result.stdout + result.stderr
    failed = [line for line in result.stderr.splitlines() if line.startswith('sil: FAILED:')]
    assert len(failed) == 1, result.stderr
    mcap = find_mcap(str(out))
    assert 'recorder' in failed[0] and f'cannot write {mcap}' in failed[0], failed[0]
    assert error_text in failed[0], failed[0]
    assert 'Traceback' not in result.stderr + result.stdout
    assert 'peer lost' in failed[0], 'the plant stopped by its policy (abort)'
    with pytest.raises(RunDataError):
        load_series(str(out))
    series, _ = load_series(str(out), recover=True)
    assert 0 < series.time_s.size < 2001, 'what reached the disk reads back, not the whole run'


def test_a_file_size_limit_ends_the_run_with_a_reason_and_keeps_the_chunks(tmp_path):
    # 1.5 MiB: the bag's first chunks (768 KiB each) fit, the 20 s run does not.
    out = tmp_path / 'limited'
    result = fly(out, prefix='ulimit -f 1536; ')
    assert_failed_on_the_disk(result, out, 'File too large')


def test_a_full_disk_ends_the_run_with_a_reason_and_keeps_the_chunks(tmp_path):
    """The recorder's bag on a small volume of its own (a tmpfs) that fills up."""
    if os.geteuid() != 0 or shutil.which('mount') is None:
        pytest.skip('mounting a small tmpfs needs root and mount(8)')
    volume = tmp_path / 'volume'
    volume.mkdir()
    mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1600k', 'tmpfs', str(volume)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs here: {mounted.stderr.strip()}')
    bag = volume / 'bag'
    try:
        result = fly(tmp_path / 'run', extra=f' --recorder-param output_dir:={bag}')
        assert_failed_on_the_disk(result, bag, 'No space left on device')
    finally:
        subprocess.run(['umount', '-l', str(volume)], capture_output=True)
