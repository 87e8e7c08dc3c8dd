"""Machine-readable node status for the runner, the bench and tests (no rclpy import).

When ``RLV_STATUS_DIR`` is set (the runner sets it to ``RUN_DIR/status``), each
node keeps ``<role>.json`` there: the plant its run state, counters and
progress while it steps, every node its exit code and CPU seconds when its
process ends. Files are replaced atomically, so a reader never sees half a
file. Without the variable nothing is written (a node started by hand).
"""

from __future__ import annotations

import json
import os

STATUS_DIR_ENV = 'RLV_STATUS_DIR'

_values: dict[tuple[str, str], dict] = {}   # what this process wrote, per (directory, role)


def status_directory() -> str | None:
    return os.environ.get(STATUS_DIR_ENV) or None


def update(role: str, **values) -> None:
    """Merge ``values`` into ``<role>.json`` (no-op without ``RLV_STATUS_DIR``)."""
    directory = status_directory()
    if directory is None:
        return
    merged = _values.setdefault((directory, role), {'role': role})
    merged.update(values)
    path = os.path.join(directory, f'{role}.json')
    temporary = f'{path}.{os.getpid()}.tmp'
    try:
        os.makedirs(directory, exist_ok=True)
        with open(temporary, 'w', encoding='utf-8') as handle:
            json.dump(merged, handle, allow_nan=True)
        os.replace(temporary, path)
    except OSError:
        pass    # status is advisory: a full disk must not stop a node's run


def read(directory: str, role: str) -> dict | None:
    """The last complete status a node wrote, or None."""
    try:
        with open(os.path.join(directory, f'{role}.json'), encoding='utf-8') as handle:
            return json.load(handle)
    except (OSError, ValueError):
        return None
