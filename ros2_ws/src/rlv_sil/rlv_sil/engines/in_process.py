"""The in-process engine: the four nodes in the caller's own process under one rclpy
executor (its own Context and locked domain) - the same settings, recording, summary and
digest as the graph engine, for tests that step through the nodes themselves. The nodes'
status files go to RUN_DIR/status as in the process graph. Reached through
``rlv_sil.engines.run(settings, run_dir, engine='in_process')``."""

from __future__ import annotations

import os
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

from rlv_common import ros_environment, status_file
from rlv_common.domain import acquire_domain_id
from rlv_common.params import ConfigurationError
from rlv_common.run_settings import RunSettings
from rlv_sil.composed import destroy_nodes, graph_node_classes, overrides
from rlv_sil.engines.options import RunOptions
from rlv_sil.engines.recorded import summarise_recording
from rlv_sil.outcome import FAILURE_INFRASTRUCTURE, FAILURE_RUN, RunOutcome, conclude
from rlv_sil.scenario import write_parameter_files

ENVIRONMENT_SET = (status_file.STATUS_DIR_ENV, ros_environment.RANGE_VARIABLE,
                   *ros_environment.PROFILE_VARIABLES)


def refusal(settings: RunSettings, options: RunOptions) -> str | None:
    """Why this run cannot fly in this process (None: it can)."""
    if settings.external_controller:
        return 'an external controller flies as its own process: use the graph engine'
    if options.guidance_replay:
        return '--guidance-replay starts the replay executable: use the graph engine'
    if options.one_process:
        return '--composed / --one-process choose processes: the in-process engine has one'
    return None


def run(settings: RunSettings, run_dir: str, options: RunOptions) -> RunOutcome:
    reason = refusal(settings, options)
    if reason is not None:
        raise ConfigurationError(f'--engine in_process: {reason}')
    status_dir = os.path.join(run_dir, 'status')
    os.makedirs(os.path.join(run_dir, 'logs'), exist_ok=True)
    settings.write(run_dir)
    write_parameter_files(settings, run_dir)
    domain, lock = acquire_domain_id(options.domain_id)
    saved = {name: os.environ.get(name) for name in ENVIRONMENT_SET}
    os.environ[status_file.STATUS_DIR_ENV] = os.path.abspath(status_dir)
    ros_environment.apply()
    if options.on_start is not None:
        options.on_start(domain)
    started = time.monotonic()
    try:
        failure, kind = spin_graph(settings, domain, options)
    finally:
        lock.close()
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    wall_s = time.monotonic() - started
    failure, kind, summary, series = summarise_recording(run_dir, settings, wall_s, failure,
                                                         kind, engine='in_process')
    return conclude(run_dir, settings, failure, kind, False, wall_s, summary, series,
                    report=options.report, on_summary=options.on_summary, log=options.log)


def spin_graph(settings: RunSettings, domain: int, options: RunOptions):
    """Build the four nodes on their settings and spin them to the end; (failure, kind)."""
    context = rclpy.Context()
    nodes = []
    try:
        rclpy.init(context=context, domain_id=domain)
        for role, node_class in graph_node_classes():
            values = {key: value for key, value in settings.nodes[role].items()
                      if key != 'use_sim_time'}
            nodes.append(node_class(context=context, parameter_overrides=overrides(values)))
        executor = (options.executor_factory or SingleThreadedExecutor)(context=context)
        for node in nodes:
            executor.add_node(node)
        deadline = time.monotonic() + options.wall_timeout_s
        while not all(node.finished for node in nodes):
            if time.monotonic() > deadline:
                return (f'in-process graph did not finish within {options.wall_timeout_s} s',
                        FAILURE_INFRASTRUCTURE)
            executor.spin_once(timeout_sec=0.1)
        plant = nodes[0]
        if plant.exit_code != 0:
            return (f'plant exited with exit code {plant.exit_code}: {plant.end_reason}',
                    FAILURE_RUN)
        return None, None
    finally:
        destroy_nodes(nodes, context)
