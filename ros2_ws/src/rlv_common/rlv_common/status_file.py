"""Machine-readable node status for the runner, the bench and tests (no rclpy import).

When ``RLV_STATUS_DIR`` is set (the runner sets it to ``RUN_DIR/status``), each
node keeps ``<role>.json`` there: the plant its run state, counters and
progress while it steps, every node its exit code and CPU seconds when its
process ends. Files are replaced atomically, so a reader never sees half a
file. Without the variable nothing is written (a node started by hand).

The plant also keeps a ``heartbeat`` counter, bumped from its own timer (``Heartbeat``):
a counter that stops moving while the process lives means its event loop is stuck,
and the runner ends such a run instead of waiting for it (``rlv_sil.engines.processes.supervise``).

The runner writes one file the other way: ``peer_lost.json``, the roles whose
process it saw end, so the plant applies its peer-loss policy at once instead
of after its own ``peer_timeout_s`` (docs/reliability.md). A file rather than a
signal: it names the role and the reason, it cannot arrive before the plant is
ready to handle it, and the plant reads it from its own timers.
"""

from __future__ import annotations

import json
import os

from rlv_common.files import write_atomic

STATUS_DIR_ENV = 'RLV_STATUS_DIR'
HEARTBEAT_PERIOD_S = 1.0
PEER_LOST = 'peer_lost'     # <status dir>/peer_lost.json: {role: reason} from the runner

_values: dict[tuple[str, str], dict] = {}   # what this process wrote, per (directory, role)


def status_directory() -> str | None:
    return os.environ.get(STATUS_DIR_ENV) or None


# The parameter values a node was built with (after defaults and validation), as it
# writes them once constructed: what a run really flew (a campaign checks its dispersions).
EFFECTIVE_PARAMETERS = 'effective_parameters'


def update(role: str, **values) -> None:
    """Merge ``values`` into ``<role>.json`` (no-op without ``RLV_STATUS_DIR``)."""
    directory = status_directory()
    if directory is None:
        return
    update_in(directory, role, **values)


def update_in(directory: str, role: str, **values) -> None:
    """``update`` into a given status directory (an engine without node processes)."""
    merged = _values.setdefault((directory, role), {'role': role})
    merged.update(values)
    _replace(directory, role, merged)


def _replace(directory: str, name: str, content: dict) -> None:
    try:
        os.makedirs(directory, exist_ok=True)
        write_atomic(os.path.join(directory, f'{name}.json'), json.dumps(content, allow_nan=True))
    except OSError:
        pass    # status is advisory: a full disk must not stop a node's run


class Heartbeat:
    """``beat(now_s)`` from a node's timer: ``heartbeat`` in ``<role>.json`` goes up by one
    at most every ``HEARTBEAT_PERIOD_S`` (a file write a second, not one per tick)."""

    def __init__(self, role: str):
        self.role = role
        self.count = 0
        self.next_beat_s = float('-inf')

    def beat(self, now_s: float) -> None:
        if now_s >= self.next_beat_s:
            self.count += 1
            self.next_beat_s = now_s + HEARTBEAT_PERIOD_S
            update(self.role, heartbeat=self.count)


def read(directory: str, role: str) -> dict | None:
    """The last complete status a node wrote, or None."""
    try:
        with open(os.path.join(directory, f'{role}.json'), encoding='utf-8') as handle:
            return json.load(handle)
    except (OSError, ValueError):
        return None


def notify_peer_lost(directory: str, role: str, reason: str) -> None:
    """The runner: add ``role`` (whose process ended) to ``peer_lost.json``."""
    notices = read(directory, PEER_LOST) or {}
    notices[role] = reason
    _replace(directory, PEER_LOST, notices)


class PeerLossNotices:
    """The plant's reader of ``peer_lost.json``: each lost role once.

    ``poll()`` costs one ``stat`` while nothing changed, so the plant may call it
    on every realtime tick. Without a status directory it never reports.
    """

    def __init__(self, directory: str | None):
        self.path = None if directory is None else os.path.join(directory, f'{PEER_LOST}.json')
        self.signature = None
        self.reported: set[str] = set()

    def poll(self) -> list[tuple[str, str]]:
        """``(role, reason)`` of the roles noticed since the last call."""
        if self.path is None:
            return []
        try:
            info = os.stat(self.path)
        except OSError:
            return []
        signature = (info.st_ino, info.st_mtime_ns, info.st_size)
        if signature == self.signature:
            return []
        self.signature = signature
        notices = read(os.path.dirname(self.path), PEER_LOST) or {}
        fresh = [(role, str(reason)) for role, reason in notices.items()
                 if role not in self.reported]
        self.reported.update(role for role, _ in fresh)
        return fresh
