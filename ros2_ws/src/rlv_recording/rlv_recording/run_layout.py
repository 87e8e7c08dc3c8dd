"""Where a run keeps its recording (no rclpy import).

A run directory holds its rosbag2 bag as ``RUN_DIR/bag/`` (``metadata.yaml`` and
``bag_0.mcap``, nothing else) beside summary.json, report.md, figures/, logs/, params/ and
status/ (docs/design.md §9). ``find_mcap`` is the one way to locate a run's MCAP; it also
takes a bag directory (one the recorder wrote by itself) or the .mcap file. The bag's one
home is this package: written by ``bag_writer`` (format: ``bag_format``), read by
``bag_reader``; ``RunDataError`` is what any reader of a recorded run raises for one it
cannot read.
"""

from __future__ import annotations

import os

import yaml


class RunDataError(RuntimeError):
    """A run directory or MCAP file that cannot be read."""


BAG_DIR_NAME = 'bag'


# libyaml's safe loader where PyYAML was built with it: the same documents, ~10x faster
# (a run's metadata.yaml is read at every look into its bag).
SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def load_yaml(stream):
    """``yaml.safe_load`` through SAFE_LOADER."""
    return yaml.load(stream, Loader=SAFE_LOADER)


def bag_directory(run_dir: str) -> str:
    """Where a run keeps its bag: ``RUN_DIR/bag``."""
    return os.path.join(run_dir, BAG_DIR_NAME)


def find_mcap(path: str) -> str:
    """The MCAP of a run directory, of a bag directory, or the .mcap file itself."""
    if os.path.isfile(path):
        return path
    if not os.path.isdir(path):
        raise RunDataError(f'{path}: no such file, run directory or bag directory')
    bag_dir = bag_directory(path) if os.path.isdir(bag_directory(path)) else path
    listed = _first_listed_file(bag_dir)
    if listed is not None:
        return listed
    files = sorted(name for name in os.listdir(bag_dir) if name.endswith('.mcap'))
    if not files:
        raise RunDataError(f'{path}: no .mcap file (neither in {BAG_DIR_NAME}/ nor in the '
                           f'directory)')
    return os.path.join(bag_dir, files[0])


def _first_listed_file(bag_dir: str) -> str | None:
    """The first file metadata.yaml lists, if it exists (rosbag2 reads the bag this way)."""
    try:
        with open(os.path.join(bag_dir, 'metadata.yaml'), encoding='utf-8') as handle:
            info = load_yaml(handle)['rosbag2_bagfile_information']
        path = os.path.join(bag_dir, info['relative_file_paths'][0])
    except (OSError, ValueError, yaml.YAMLError, TypeError, KeyError, IndexError,
            RecursionError):       # ValueError: not UTF-8, a NUL in the path
        return None
    return path if os.path.isfile(path) else None
