"""A controller under test that is not ours (docs/interface.md): its command and process.

``scripts/sil.sh --controller-command "CMD ARGS"`` (scenario key ``controller_command``)
starts CMD in place of our ``controller_node``: split as a shell would, run without a
shell, with the caller's environment plus the run's ROS environment, and
``--ros-args -p use_sim_time:=true`` appended (a second ``--ros-args`` section is valid).
It cannot write our status file, so the runner writes ``status/controller.json`` for it
from what the kernel reports of the process: its exit code and its CPU time.
"""

from __future__ import annotations

import os
import subprocess

from rlv_common.files import write_atomic

SIM_TIME_ARGUMENTS = ('--ros-args', '-p', 'use_sim_time:=true')


def command(controller_command: str) -> list[str]:
    from rlv_sil.scenario import command_words
    return [*command_words(controller_command), *SIM_TIME_ARGUMENTS]


class RusagePopen(subprocess.Popen):
    """A Popen that keeps the child's resource usage when it is reaped (``os.wait4``)."""

    rusage = None

    def _wait_keeping_rusage(self, pid, flags):
        reaped, status, rusage = os.wait4(pid, flags)
        if reaped == pid:
            self.rusage = rusage
        return reaped, status

    def _internal_poll(self, *args, **kwargs):
        kwargs['_waitpid'] = self._wait_keeping_rusage
        return super()._internal_poll(*args, **kwargs)

    def _try_wait(self, wait_flags):
        try:
            return self._wait_keeping_rusage(self.pid, wait_flags)
        except ChildProcessError:
            return self.pid, 0


def write_status(status_dir: str, process: RusagePopen, controller_command: str) -> None:
    """``status/controller.json`` of an ended external controller, as our nodes write theirs."""
    import json
    values = {'role': 'controller', 'external': True, 'command': controller_command,
              'exit_code': process.returncode}
    if process.rusage is not None:
        values.update(cpu_user_s=process.rusage.ru_utime, cpu_system_s=process.rusage.ru_stime,
                      max_rss_kib=process.rusage.ru_maxrss)
    try:
        write_atomic(os.path.join(status_dir, 'controller.json'), json.dumps(values))
    except OSError:
        pass    # status is advisory: a full disk must not cost the run's verdict
