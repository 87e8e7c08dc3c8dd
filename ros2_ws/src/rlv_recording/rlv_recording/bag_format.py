"""rosbag2 Jazzy bag metadata as text, in yaml-cpp's style (no rclpy import).

rosbag2 writes ``metadata.yaml`` and the MCAP ``rosbag2`` metadata record with yaml-cpp
(docs/design.md §9): block style, two-space indent, sequences indented under their key,
``""`` for an empty string, ``~`` for an empty map, ``[]`` for an empty sequence, no
anchors, no trailing newline. ``emit`` writes that subset for dicts, lists, str, int, bool.
"""

from __future__ import annotations

import re

BAG_FORMAT_VERSION = 9
STORAGE_IDENTIFIER = 'mcap'
UNSET_START_NS = 2**63 - 1      # rosbag2's starting time before the first message
NS_PER_S = 1_000_000_000

# A string yaml-cpp writes without quotes; anything else gets double quotes.
_PLAIN = re.compile(r'^[A-Za-z_/][A-Za-z0-9_/.\-]*$')
_RESERVED = {'true', 'false', 'yes', 'no', 'on', 'off', 'null', 'y', 'n'}


def _scalar(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if _PLAIN.match(text) and text.lower() not in _RESERVED:
        return text
    return '"' + text.replace('\\', '\\\\').replace('"', '\\"').replace('\n', '\\n') + '"'


def _lines(value, indent: int) -> list[str]:
    """Block lines of a non-empty dict or list at ``indent``."""
    pad = ' ' * indent
    lines = []
    if isinstance(value, dict):
        for key, item in value.items():
            if isinstance(item, (dict, list)) and item:
                lines.append(f'{pad}{key}:')
                lines += _lines(item, indent + 2)
            elif isinstance(item, list):
                lines += [f'{pad}{key}:', f'{pad}  []']
            else:
                lines.append(f'{pad}{key}: {"~" if isinstance(item, dict) else _scalar(item)}')
        return lines
    for item in value:
        if isinstance(item, (dict, list)) and item:
            inner = _lines(item, indent + 2)
            lines.append(f'{pad}- {inner[0][indent + 2:]}')
            lines += inner[1:]
        else:
            lines.append(f'{pad}- {"~" if item == {} else "[]" if item == [] else _scalar(item)}')
    return lines


def emit(value) -> str:
    """``YAML::Dump`` of ``value``: no trailing newline."""
    if isinstance(value, (dict, list)) and not value:
        return '~' if isinstance(value, dict) else '[]'
    return '\n'.join(_lines(value, 0))


def duration_map(time_ns: int) -> dict:
    """An rmw_time_t as rosbag2 writes it; rclpy's infinite duration gives rosbag2's
    ``sec: 9223372036, nsec: 854775807``."""
    return {'sec': time_ns // NS_PER_S, 'nsec': time_ns % NS_PER_S}


def qos_profile_map(history: str, depth: int, reliability: str, durability: str,
                    deadline_ns: int, lifespan_ns: int, liveliness: str,
                    lease_ns: int, avoid_ros_namespace_conventions: bool) -> dict:
    """One ``offered_qos_profiles`` entry, keys and spellings as rosbag2 (qos.cpp)."""
    return {'history': history, 'depth': depth, 'reliability': reliability,
            'durability': durability, 'deadline': duration_map(deadline_ns),
            'lifespan': duration_map(lifespan_ns), 'liveliness': liveliness,
            'liveliness_lease_duration': duration_map(lease_ns),
            'avoid_ros_namespace_conventions': avoid_ros_namespace_conventions}


def contract_qos_map(qos) -> dict:
    """A contract ``Qos`` (rlv_common.contract) as its publisher offers it: the other
    policies are the rmw defaults, as the graph reports them (zero durations)."""
    return qos_profile_map(qos.history, qos.depth, qos.reliability, qos.durability, 0, 0,
                           'system_default', 0, False)


def offered_qos_map(qos) -> dict:
    """A publisher's QoS as the graph reports it, in rosbag2's spelling (enum names)."""
    return qos_profile_map(
        qos.history.name.lower(), qos.depth, qos.reliability.name.lower(),
        qos.durability.name.lower(), qos.deadline.nanoseconds, qos.lifespan.nanoseconds,
        qos.liveliness.name.lower(), qos.liveliness_lease_duration.nanoseconds,
        bool(qos.avoid_ros_namespace_conventions))


def bag_information(topics: list[dict], file_name: str, start_ns: int, duration_ns: int,
                    custom_data: dict[str, str], ros_distro: str) -> dict:
    """The BagMetadata map, key order as rosbag2's encoder. ``topics`` entries hold
    name, type, offered_qos_profiles (list of maps), type_description_hash, message_count."""
    total = sum(topic['message_count'] for topic in topics)
    return {
        'version': BAG_FORMAT_VERSION,
        'storage_identifier': STORAGE_IDENTIFIER,
        'duration': {'nanoseconds': duration_ns},
        'starting_time': {'nanoseconds_since_epoch': start_ns},
        'message_count': total,
        'topics_with_message_count': [
            {'topic_metadata': {'name': topic['name'], 'type': topic['type'],
                                'serialization_format': 'cdr',
                                'offered_qos_profiles': topic['offered_qos_profiles'],
                                'type_description_hash': topic['type_description_hash']},
             'message_count': topic['message_count']} for topic in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [file_name],
        'files': [{'path': file_name,
                   'starting_time': {'nanoseconds_since_epoch': start_ns},
                   'duration': {'nanoseconds': duration_ns},
                   'message_count': total}],
        'custom_data': dict(custom_data),
        'ros_distro': ros_distro,
    }


def metadata_yaml(information: dict) -> str:
    """``metadata.yaml`` as rosbag2's MetadataIo writes it."""
    return emit({'rosbag2_bagfile_information': information})
