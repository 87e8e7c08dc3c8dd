"""Workarounds that reach below Python into Linux and glibc: the one module that does.

- ``TeardownWatch``: destroying a node deadlocked in about 1 of 40 node-by-node processes
  inside Fast DDS 2.14 (the version the Jazzy wheels carry), caught with gdb: the main
  thread spins in ``eprosima::fastdds::dds::DomainParticipant::set_listener``, called by
  ``rmw_fastrtps_shared_cpp::destroy_participant`` while it holds the GIL (it waits for
  the listener's running callbacks to return), while a discovery thread sits in that
  listener's ``onReaderDiscovery`` and never returns. The closest upstream reports are
  eProsima/Fast-DDS#6193 (deadlock on reader / writer destruction, open) and #2500 (a
  hang on participant removal); no upstream fix of this exact path was found. No Python
  thread can act while the GIL is held, so a POSIX timer (glibc's ``struct sigevent`` /
  ``struct itimerspec``, by ctypes) whose own thread calls ``_exit`` ends the process.
- ``die_with_parent``: ``prctl(PR_SET_PDEATHSIG, SIGTERM)`` in a child of the runner, so no
  node outlives its run when the runner is killed (the nodes run in their own sessions).
- ``thread_cpu_seconds``: this process's CPU by thread kind, from ``/proc/self/task`` (the
  Python thread against Fast DDS's own threads, for the bench's per-step budget).
"""

from __future__ import annotations

import ctypes
import faulthandler
import os
import signal
import sys

TEARDOWN_LIMIT_S = 5.0
PR_SET_PDEATHSIG = 1


class _SigVal(ctypes.Union):
    _fields_ = [('sival_int', ctypes.c_int), ('sival_ptr', ctypes.c_void_p)]


class _SigEvent(ctypes.Structure):      # glibc's struct sigevent (64 bytes)
    _fields_ = [('sigev_value', _SigVal), ('sigev_signo', ctypes.c_int),
                ('sigev_notify', ctypes.c_int), ('sigev_notify_function', ctypes.c_void_p),
                ('sigev_notify_attributes', ctypes.c_void_p), ('_pad', ctypes.c_int * 8)]


class _TimeSpec(ctypes.Structure):
    _fields_ = [('tv_sec', ctypes.c_long), ('tv_nsec', ctypes.c_long)]


class _ITimerSpec(ctypes.Structure):
    _fields_ = [('it_interval', _TimeSpec), ('it_value', _TimeSpec)]


class TeardownWatch:
    """Ends the process with the run's ``exit_code`` if the ROS teardown hangs.

    The run's work is done and reported when it starts. Destroying a node (Fast DDS 2.14
    deleting its participant while a peer's endpoints are removed) deadlocked in about 1
    of 40 node-by-node processes, inside a native call that holds the GIL, so no Python
    thread can act: faulthandler's own thread prints the stacks after TEARDOWN_LIMIT_S,
    and a POSIX timer whose glibc thread calls ``_exit(exit_code)`` ends the process half
    a second later.
    """

    SIGEV_THREAD, CLOCK_MONOTONIC = 2, 1

    def __init__(self, exit_code: int):
        sys.stdout.flush()
        sys.stderr.flush()
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.libc.fflush(None)
        faulthandler.dump_traceback_later(TEARDOWN_LIMIT_S, exit=False)
        event = _SigEvent(sigev_notify=self.SIGEV_THREAD)
        event.sigev_value.sival_int = exit_code
        event.sigev_notify_function = ctypes.cast(self.libc._exit, ctypes.c_void_p)
        self.timer = ctypes.c_void_p()
        if self.libc.timer_create(self.CLOCK_MONOTONIC, ctypes.byref(event),
                                  ctypes.byref(self.timer)) != 0:
            self.timer = None       # then only the stacks: nothing else can end the process
            return
        limit_s = TEARDOWN_LIMIT_S + 0.5
        expiry = _ITimerSpec(it_value=_TimeSpec(int(limit_s), int(limit_s % 1 * 1e9)))
        self.libc.timer_settime(self.timer, 0, ctypes.byref(expiry), None)

    def cancel(self) -> None:
        faulthandler.cancel_dump_traceback_later()
        if self.timer is not None:
            self.libc.timer_delete(self.timer)


def hard_exit(exit_code: int) -> None:
    """Flush every stream (Python's and C's) and end the process without finalisers."""
    sys.stdout.flush()
    sys.stderr.flush()
    ctypes.CDLL(None).fflush(None)
    os._exit(exit_code)


def die_with_parent(niceness: int = 0) -> None:
    """In a child process before exec: get SIGTERM when the parent dies; then renice.

    The runner starts its nodes in their own sessions (a terminal's Ctrl-C reaches only the
    runner, which then stops them in order); without this a killed runner would leave
    orphans on its ROS domain.
    """
    try:
        libc = ctypes.CDLL('libc.so.6', use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass
    if niceness:
        os.nice(niceness)


def thread_kind(name: str) -> str:
    """A thread's name without its numbers: Fast DDS names its threads by function and
    port or id ('dds.udp.7412', 'dds.ev.3'); the interpreter's main thread has the
    process's name."""
    kind = name.rstrip('0123456789.').strip()
    return kind or name


def thread_cpu_seconds() -> dict[str, float]:
    """CPU seconds (user + system) of this process's live threads, summed by thread kind;
    the main thread is 'main'. Empty where /proc is not Linux's."""
    ticks = os.sysconf('SC_CLK_TCK')
    own = os.getpid()
    totals: dict[str, float] = {}
    try:
        tasks = os.listdir('/proc/self/task')
    except OSError:
        return totals
    for task in tasks:
        try:
            with open(f'/proc/self/task/{task}/stat', encoding='ascii') as handle:
                stat = handle.read()
        except OSError:
            continue                    # the thread ended meanwhile
        name = stat[stat.index('(') + 1:stat.rindex(')')]
        fields = stat[stat.rindex(')') + 2:].split()
        kind = 'main' if int(task) == own else thread_kind(name)
        # fields[11], fields[12]: utime, stime (the 14th and 15th of proc(5)'s stat)
        totals[kind] = totals.get(kind, 0.0) + (int(fields[11]) + int(fields[12])) / ticks
    return totals
