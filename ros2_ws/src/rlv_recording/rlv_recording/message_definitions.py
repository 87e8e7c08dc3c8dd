"""ros2msg schema text and RIHS01 type hashes from the installed interface files.

Schema layout as rosbag2 Jazzy's LocalMessageDefinitionSource writes it (docs/design.md §9):
the root type's ``.msg`` bytes verbatim, then each dependency not yet written, as
``"\\n" + 80 "=" + "\\nMSG: pkg/Type\\n"`` and its ``.msg`` text, followed at once by its own
dependencies (depth first). A message's dependencies come in sorted order (rosbag2 keeps
them in a ``std::set``), named as the field type is written (``std_msgs/Header``).
"""

from __future__ import annotations

import json
import os
import re

from ament_index_python.packages import get_package_share_directory

SEPARATOR = '=' * 80
# rosbag2's own primitive list: ``wstring`` is absent there, as it is here.
PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
              'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'}
# The field-type pattern rosbag2 applies to the whole file text.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_TYPE_NAME = re.compile(r'^([a-zA-Z0-9_]+)/(?:msg/)?([a-zA-Z0-9_]+)$')


def split_type(type_name: str) -> tuple[str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, Type)."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise ValueError(f'not a message type name: {type_name!r}')
    return match.group(1), match.group(2)


def interface_file(type_name: str, extension: str) -> str:
    package, name = split_type(type_name)
    return os.path.join(get_package_share_directory(package), 'msg', f'{name}.{extension}')


def _msg_text(type_name: str) -> str:
    with open(interface_file(type_name, 'msg'), 'rb') as handle:
        return handle.read().decode('utf-8')


def dependencies(type_name: str, text: str) -> list[str]:
    """Field types of ``text`` that are messages, sorted, as rosbag2 names them."""
    package = split_type(type_name)[0]
    found = {field if '/' in field else f'{package}/{field}'
             for field in _FIELD_TYPE.findall(text) if field not in PRIMITIVES}
    return sorted(found)


def ros2msg_schema(type_name: str) -> str:
    """Schema text for ``pkg/msg/Type`` exactly as rosbag2 stores it in MCAP."""
    seen: set[str] = set()

    def full_text(name: str) -> str:
        text = _msg_text(name)
        for dependency in dependencies(name, text):
            if dependency not in seen:
                seen.add(dependency)
                text += f'\n{SEPARATOR}\nMSG: {dependency}\n' + full_text(dependency)
        return text

    return full_text(type_name)


def type_description_hash(type_name: str) -> str:
    """The RIHS01 hash of ``pkg/msg/Type`` from its installed ``.json`` ('' if absent)."""
    try:
        with open(interface_file(type_name, 'json'), encoding='utf-8') as handle:
            hashes = json.load(handle)['type_hashes']
    except (OSError, ValueError, KeyError, LookupError):
        return ''
    return next((entry['hash_string'] for entry in hashes
                 if entry.get('type_name') == type_name), '')
