"""YAML documents a user writes (campaign specs, tolerance files), read with YAML 1.2 floats.

PyYAML follows YAML 1.1, where ``5.0e3`` and ``1e-3`` are strings; a user writing a
tolerance or a dispersion means numbers (no rclpy).
"""

from __future__ import annotations

import re

import yaml


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(?:[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?|\.[0-9_]+(?:[eE][-+]?'
               r'[0-9]+)?|[0-9][0-9_]*[eE][-+]?[0-9]+|\.inf|\.Inf|\.INF|\.nan|\.NaN|\.NAN)$'),
    list('-+0123456789.'))


def load(stream):
    """One document of ``stream`` (a file or a string); yaml.YAMLError as PyYAML raises it."""
    return yaml.load(stream, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
