"""Common ``main`` for the graph's nodes: init, spin until done, clean exit.

A node class sets ``self.finished = True`` and ``self.exit_code`` when its run
is over, and implements ``on_signal()`` (what an interrupted run means for it)
and ``close()``. Configuration errors end the process with one line on stderr and exit
code 2, never a traceback; SIGINT / SIGTERM shut the node down cleanly (its
``close()`` runs, so a recorder finalises its file). ``STACK_DUMP_SIGNAL`` prints every
thread's Python stack to stderr (the node's log) and the node goes on. Once the run's
work is done and reported (``exit_code`` in the status file), a DDS teardown that hangs
ends the process after ``linux_workarounds.TEARDOWN_LIMIT_S`` with its stacks in the log and
the run's exit code (``linux_workarounds.TeardownWatch``).
"""

from __future__ import annotations

import faulthandler
import os
import resource
import signal
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from rlv_common import ros_environment, status_file
from rlv_common.exit_codes import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from rlv_common.linux_workarounds import TeardownWatch, hard_exit, thread_cpu_seconds
from rlv_common.params import EXECUTOR, ConfigurationError
from rlv_common.protocol import STACK_DUMP_SIGNAL


def make_executor(context=None, kind: str = 'events'):
    """The executor of a node process: ``kind`` is one of ``params.EXECUTORS`` (the nodes'
    ``executor`` parameter; events measured ~40 % faster per step)."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def executor_kind(nodes) -> str:
    """One executor for all: the single-threaded one if any node needs it (the recorder:
    the events executor cannot call a subscription callback with its message info), else
    the first node's ``executor`` parameter."""
    if any(getattr(node, 'EXECUTOR', None) == 'single' for node in nodes):
        return 'single'
    for node in nodes:
        if node.has_parameter(EXECUTOR.name):
            return node.get_parameter(EXECUTOR.name).value
    return EXECUTOR.default


def spin_until_finished(executor, nodes, poll_s: float = 0.2, stop_requested=lambda: False):
    """Spin ``executor`` until every node in ``nodes`` reports ``finished``."""
    while rclpy.ok(context=executor.context) and not all(node.finished for node in nodes):
        if stop_requested():
            return
        executor.spin_once(timeout_sec=poll_s)


def drain(executor, node, quiet_spins: int = 3, limit_s: float = 2.0) -> None:
    """Process what already arrived before stopping, for nodes that must not lose it.

    A node with a ``work_done()`` counter (the recorder) is spun until the
    counter stops moving for ``quiet_spins`` spins, or ``limit_s`` at most:
    messages the DDS layer has acknowledged may still wait in the reader queue.
    """
    work_done = getattr(node, 'work_done', None)
    if work_done is None:
        return
    deadline = time.monotonic() + limit_s
    last, quiet = work_done(), 0
    while quiet < quiet_spins and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
        current = work_done()
        quiet = quiet + 1 if current == last else 0
        last = current


def run(node_class, args=None, name: str | None = None) -> int:
    """Run one node in its own process; returns the exit code."""
    return run_composed([(name or node_class.__name__, node_class)], args)


def run_composed(nodes_to_run, args=None) -> int:
    """Run ``[(label, node_class), ...]`` in this process under one executor.

    One node is the ordinary node process; several are a composed graph (as a
    component container runs them). The exit code is the first non-zero one of
    the nodes in order, else 0; every label gets its own status file entry, and
    the process's CPU goes to the first label (the whole process's cost).
    """
    # Own signal handling: SIGINT / SIGTERM end the spin loop while the context is
    # still valid, so close() can publish a last status and finalise files.
    faulthandler.register(getattr(signal, STACK_DUMP_SIGNAL), all_threads=True)
    ros_environment.apply()     # loopback only, before rclpy reads it
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = {'signal': None}

    def request_stop(signum, _frame):
        stop['signal'] = signum
    previous = {sig: signal.signal(sig, request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    nodes = {}
    executor = None
    exit_codes = {label: EXIT_OK for label, _ in nodes_to_run}
    label = nodes_to_run[0][0]
    try:
        for label, node_class in nodes_to_run:
            nodes[label] = node_class()
            # The node is up (its endpoints exist): what a test or a tool can wait on.
            status_file.update(label, pid=os.getpid())
        executor = make_executor(kind=executor_kind(nodes.values()))
        for node in nodes.values():
            executor.add_node(node)
        spin_until_finished(executor, list(nodes.values()),
                            stop_requested=lambda: stop['signal'] is not None)
        for label, node in nodes.items():
            if stop['signal'] is not None and not node.finished:
                node.get_logger().info(f'{label}: stopping on signal {stop["signal"]}')
                node.on_signal()
                drain(executor, node)
            exit_codes[label] = node.exit_code
    except ConfigurationError as error:
        print(f'[{label}] configuration error: {error}', file=sys.stderr, flush=True)
        status_file.update(label, message=f'configuration error: {error}', failed=True)
        exit_codes[label] = EXIT_USAGE
    except (KeyboardInterrupt, ExternalShutdownException):
        exit_codes.update({label: node.exit_code for label, node in nodes.items()})
    except Exception as error:
        # Still a crash (traceback and exit 1), but the reason reaches the runner.
        status_file.update(label, message=f'crashed: {type(error).__name__}: {error}',
                           failed=True)
        exit_codes[label] = EXIT_FAILED
        raise
    finally:
        try:
            if executor is not None:
                # Release the nodes' entities while nodes and context live (rclpy's order).
                for node in nodes.values():
                    executor.remove_node(node)
                executor.shutdown()
            for label, node in reversed(list(nodes.items())):
                try:
                    node.close()
                    # close() can still fail a run (a recorder that cannot finalise its file).
                    exit_codes[label] = exit_codes[label] or node.exit_code
                except Exception:
                    exit_codes[label] = exit_codes[label] or EXIT_FAILED
                    raise
        finally:
            usage = resource.getrusage(resource.RUSAGE_SELF)
            # Where the CPU of a run went, for the runner and the bench: by thread kind
            # (Python's main thread, Fast DDS's threads) and the context switches (the
            # voluntary ones are the waits a message or a timer ended).
            for index, (label, _) in enumerate(nodes_to_run):
                cpu = {} if index else {'cpu_user_s': usage.ru_utime,
                                        'cpu_system_s': usage.ru_stime,
                                        'max_rss_kib': usage.ru_maxrss,
                                        'voluntary_switches': usage.ru_nvcsw,
                                        'involuntary_switches': usage.ru_nivcsw,
                                        'thread_cpu_s': thread_cpu_seconds()}
                status_file.update(label, exit_code=exit_codes[label], **cpu)
            exit_code = next((code for code in exit_codes.values() if code != EXIT_OK),
                             EXIT_OK)
            watch = TeardownWatch(exit_code)
            for node in nodes.values():
                node.destroy_node()
            rclpy.try_shutdown()
            executor = None     # its destructor runs now, under the same watch
            watch.cancel()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    return exit_code


def main_for(node_class, name: str):
    """Build a console-script ``main`` for ``node_class``: past ``run`` nothing is left to
    do, so the interpreter's finalisers are skipped."""
    def main(args=None):
        hard_exit(run(node_class, args=args, name=name))
    return main
