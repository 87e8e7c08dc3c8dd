"""Text read from a file, fit for a one-line message (no rclpy import).

Every reading error of the bench is one line (docs/reliability.md); a name or a value taken
from a damaged file may hold a line break or a control character, which would break it.
"""

from __future__ import annotations


def shown(text: str) -> str:
    """``text`` as it is when printable, else quoted with its escapes."""
    return text if text.isprintable() else repr(text)
