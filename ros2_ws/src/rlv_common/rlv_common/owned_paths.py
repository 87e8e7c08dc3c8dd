"""What a run directory owns (no rclpy; docs/reliability.md "Path safety").

A file the bench reads may name paths to read - a guidance CSV, an aerodynamic table, a
base scenario - anywhere: that is the user's choice. What the bench writes stays inside
the directory it owns: a run directory, a campaign's output directory. So a name that
becomes a directory is one path component, and a directory the bench reads and then writes
into (report.sh, compare.sh, replay.sh, a resumed campaign) holds no symbolic link that
leads out of it: reading through one would analyse another run's files, and writing
through one (``figures -> /elsewhere``) would write outside.
"""

from __future__ import annotations

import os

# A run directory is shallow (bag/, logs/, params/, status/, figures/); deeper is not ours.
MAX_DEPTH = 4


class PathRefused(ValueError):
    """A path that would read or write outside what the bench owns; one line."""


def component(name: str, what: str) -> str:
    """``name`` as one path component (a run or campaign directory is named after it)."""
    if (not isinstance(name, str) or name in ('', '.', '..') or '/' in name or '\\' in name
            or '\0' in name or not name.isprintable()):
        raise PathRefused(f'{what}: {name!r} cannot name a directory (one path component: '
                          f'no /, no .., printable)')
    return name


def within(root: str, path: str) -> bool:
    """Whether ``path``, its links resolved, lies inside ``root`` (resolved too)."""
    root = os.path.realpath(root)
    return os.path.commonpath([root, os.path.realpath(path)]) == root


def links_out(directory: str) -> list[tuple[str, str]]:
    """(link, its resolved target) of every symbolic link under ``directory`` that leads out
    of it, links to directories not followed."""
    found = []
    root = os.path.realpath(directory)
    for parent, directories, files in os.walk(directory, followlinks=False):
        depth = os.path.relpath(parent, directory).count(os.sep)
        if depth >= MAX_DEPTH:
            directories[:] = []
        for name in directories + files:
            path = os.path.join(parent, name)
            if os.path.islink(path) and not within(root, path):
                found.append((path, os.path.realpath(path)))
    return found


def check_owned_directory(directory: str, what: str = 'run directory') -> str:
    """``directory`` itself; PathRefused naming the first link out of it."""
    if os.path.isdir(directory):
        leaks = links_out(directory)
        if leaks:
            link, target = leaks[0]
            more = f' (and {len(leaks) - 1} more)' if len(leaks) > 1 else ''
            raise PathRefused(f'{link}: a symbolic link out of the {what} (to {target}){more}; '
                              f'the bench reads and writes only inside it')
    return directory
