"""What a caller may ask of a run besides its settings, for every engine (no rclpy)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


def _discard(line: str) -> None:
    pass


@dataclass
class RunOptions:
    """``on_start(domain_id)`` runs once the graph is about to start, ``on_nodes({role:
    pid})`` once every node process is started (the soak samples them),
    ``on_progress(plant_status)`` while it steps, ``on_summary(summary)`` once summary.json
    is written (before the report); ``log(line)`` receives the engine's own remarks."""

    report: bool = True                 # report.md and figures after the summary
    record: bool = True                 # direct engine: False keeps the recording in memory
    domain_id: int | str = 'auto'       # a ROS_DOMAIN_ID, or 'auto': a free one, locked
    guidance_replay: str | None = None  # graph engine: replay this bag's guidance commands
    one_process: tuple[str, ...] = ()   # graph engine: these roles in one process
    on_start: Callable | None = None
    on_nodes: Callable | None = None
    on_progress: Callable | None = None
    on_summary: Callable | None = None
    log: Callable[[str], None] = _discard
    executor_factory: Callable | None = None   # in-process engine: the rclpy executor class
    wall_timeout_s: float = 600.0              # in-process engine: give up after this long
