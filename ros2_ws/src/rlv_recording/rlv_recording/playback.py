"""A recording's messages and their recorded pace (no rclpy import): what the replay node
republishes into a graph and what the live replay serves to Foxglove."""

from __future__ import annotations

import struct
from dataclasses import dataclass

from rlv_common import cdr, contract
from rlv_common.one_line import shown
from rlv_recording.bag_reader import CorruptRecording, iter_messages
from rlv_recording.run_layout import RunDataError, find_mcap

# Lockstep plumbing of the recorded graph: never replayed into a graph unless asked for.
NOT_REPLAYED_BY_DEFAULT = {contract.CLOCK.name, contract.PLANT_STATUS.name,
                           contract.LOCKSTEP_READY.name, contract.RECORDER_ACK.name}


@dataclass(frozen=True)
class RecordedMessage:
    topic: str
    data: bytes
    log_time_ns: int
    stamp_ns: int       # the step the message belongs to (header_stamp_ns)


@dataclass(frozen=True)
class Recording:
    messages: list          # RecordedMessage in log-time order
    types: dict             # topic -> type name
    schemas: dict           # type name -> ros2msg schema text, as recorded


def header_stamp_ns(type_name: str, fields: list[str], data: bytes, log_time_ns: int) -> int:
    """The message's own stamp (its Header's, or a Clock's time); else its log time.

    A bag's publish time is the publisher's wall clock (as rosbag2 records it),
    so the step a message belongs to is read from the CDR itself.
    """
    if fields[:1] == ['header'] or type_name == contract.CLOCK.type_name:
        return cdr.unpack_stamp_ns(data)
    return log_time_ns


def load_recording(path: str, topics: set[str] | None,
                   skipped: set[str] = frozenset(NOT_REPLAYED_BY_DEFAULT),
                   recover: bool = False) -> Recording:
    """The selected ``topics`` (None: all but ``skipped``) of a run directory or MCAP, read
    through ``bag_reader`` (every CRC checked; ``recover``: the intact chunks)."""
    from rlv_common.messages import message_class
    mcap_path = find_mcap(path)
    messages, types, schemas, fields = [], {}, {}, {}
    for channel, message in iter_messages(path, topics, recover):
        if topics is None and channel.topic in skipped:
            continue
        type_name = channel.schema_name
        if type_name not in fields:
            try:
                fields[type_name] = list(message_class(type_name).get_fields_and_field_types())
                schemas[type_name] = channel.schema_data.decode('utf-8')
            except (AttributeError, ImportError, ValueError, TypeError) as error:
                raise RunDataError(f'{mcap_path}: {shown(channel.topic)} is recorded as '
                                   f'{shown(type_name) or "no schema"}, which cannot be replayed '
                                   f'({error})') from None
        types[channel.topic] = type_name
        try:
            stamp_ns = header_stamp_ns(type_name, fields[type_name], message.data,
                                       message.log_time)
        except struct.error:
            raise CorruptRecording(mcap_path, message.offset,
                                   f'a {shown(channel.topic)} message is too short for its '
                                   f'stamp') from None
        messages.append(RecordedMessage(channel.topic, message.data, message.log_time,
                                        stamp_ns))
    messages.sort(key=lambda recorded: recorded.log_time_ns)     # stable: file order in a tie
    if topics is not None:
        absent = sorted(topics - set(types))
        if absent:
            raise RunDataError(f'{mcap_path}: no recorded messages on {", ".join(absent)}')
    if not messages:
        raise RunDataError(f'{mcap_path}: nothing to replay')
    return Recording(messages, types, schemas)


class Pace:
    """The recorded timing: a message is due ``(log time - first log time) / rate`` of wall
    time after the start (log time is simulated time, so rate 1 is simulated pace, as
    ``ros2 bag play``); with ``loop`` it starts over at the end."""

    def __init__(self, messages: list, rate: float = 1.0, loop: bool = False):
        self.messages = messages
        self.rate = rate
        self.loop = loop
        self.next_index = 0
        self.started_wall_s: float | None = None
        self.rounds = 0             # completed passes

    def due(self, now_s: float) -> tuple[list, float]:
        """(the messages due at ``now_s``, seconds until the next one; -1 when done)."""
        if self.started_wall_s is None:
            self.started_wall_s = now_s
        first_ns = self.messages[0].log_time_ns
        due = []
        while self.next_index < len(self.messages):
            message = self.messages[self.next_index]
            due_s = self.started_wall_s + (message.log_time_ns - first_ns) * 1e-9 / self.rate
            if due_s > now_s:
                return due, due_s - now_s
            due.append(message)
            self.next_index += 1
        self.rounds += 1
        if self.loop:
            self.next_index = 0
            self.started_wall_s = None
            return due, 0.0
        return due, -1.0
