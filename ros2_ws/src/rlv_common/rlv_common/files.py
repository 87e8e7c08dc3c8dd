"""Writing a run's files (no rclpy): the one atomic write of the bench."""

from __future__ import annotations

import contextlib
import os


@contextlib.contextmanager
def replaced_atomically(path: str):
    """Yield a temporary path beside ``path``; once the block wrote it, rename it over
    ``path``: a reader sees the old file or the new one, never half of one. On an error
    the temporary file is removed and the old file stays."""
    temporary = f'{path}.{os.getpid()}.tmp'
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def write_atomic(path: str, text: str) -> None:
    """``text`` into ``path`` through ``replaced_atomically``."""
    with replaced_atomically(path) as temporary:
        with open(temporary, 'w', encoding='utf-8') as handle:
            handle.write(text)
