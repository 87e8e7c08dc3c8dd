"""Fuzzing the contract's messages (docs/reliability.md, "Bad input files: specs, scenarios,
profiles, tables, messages"). The bytes side: every topic's codec, as a node's raw
subscription and the bag reader call it, decodes arbitrary bytes and mutations of valid
messages to a value or a one-line CdrError, and gives back bit for bit what it encoded
(NaN, inf and huge values included). The node side: what the plant's stepper, which every
torque, acknowledgement and guidance command reaches, does with any stamp and any field
value: it never integrates a non-finite or absurd torque, never raises, and accounts for
every torque it gets."""

from __future__ import annotations

import math
import struct

import numpy as np
from fuzz_inputs import mutated, only_refused_with_one_line
from fuzzing import fuzz_settings
from hypothesis import given
from hypothesis import strategies as st
from rlv_recording.bag_reader import RawMessage
from rlv_recording.run_layout import RunDataError
from test_plant_stepper import PERIOD_NS, START_S, started

from rlv_analysis.run_data import decode_message
from rlv_common import cdr, contract
from rlv_common.reference_vehicle import NOMINAL_INERTIA_KGM2
from rlv_controller.laws import LAWS, make_law

STAMPED = [topic for topic in vars(contract).values()
           if isinstance(topic, contract.Topic) and topic.codec is not None]
DECODED = [topic for topic in vars(contract).values()
           if isinstance(topic, contract.Topic) and topic.message_codec is not None]
CLOCK_CODECS = {type(contract.CLOCK.codec)}

floats = st.floats(allow_nan=True, allow_infinity=True) | st.sampled_from(
    [1e308, -1e308, 5e-324, -0.0, 1e9, -1e9, 1e9 + 1])
stamps_ns = st.integers(0, (2 ** 31 - 1) * cdr.NS_PER_S)


def decoded_or_refused(topic, data: bytes):
    with only_refused_with_one_line(cdr.CdrError, RunDataError):
        if topic.codec is not None:
            return topic.codec.decode(data)
        # As the bag reader hands it: the record's bytes and its byte in the file (this
        # file stands in for the bag, so the error names a file that exists).
        return decode_message(topic, RawMessage(0, 0, 0, 0, data, 0), __file__)
    return None


def bits(value: float) -> bytes:
    return struct.pack('<d', value)


def test_every_topic_of_the_contract_is_fuzzed():
    names = {topic.name for topic in STAMPED + DECODED}
    assert {contract.TORQUE_COMMAND.name, contract.ATTITUDE.name, contract.CLOCK.name,
            contract.RECORDER_ACK.name, contract.PLANT_STATUS.name,
            contract.GEODETIC.name} <= names


@fuzz_settings('messages')
@given(topic=st.sampled_from(STAMPED + DECODED), data=st.binary(max_size=200))
def test_arbitrary_bytes_on_any_topic_decode_or_are_one_line(topic, data):
    decoded_or_refused(topic, data)


@fuzz_settings('messages')
@given(topic=st.sampled_from(STAMPED), stamp_ns=stamps_ns,
       values=st.tuples(floats, floats, floats), data=st.data())
def test_a_stamped_message_round_trips_and_its_mutations_are_one_line(topic, stamp_ns, values,
                                                                    data):
    if type(topic.codec) in CLOCK_CODECS:
        encoded = topic.codec.encode(stamp_ns)
        assert topic.codec.decode(encoded) == stamp_ns
    else:
        encoded = topic.codec.encode(stamp_ns, *values)
        stamp, *decoded = topic.codec.decode(encoded)
        assert stamp == stamp_ns
        assert [bits(v) for v in decoded] == [bits(v) for v in values]
    decoded_or_refused(topic, data.draw(mutated(encoded)))


@fuzz_settings('messages')
@given(topic=st.sampled_from(DECODED), data=st.data())
def test_a_mutated_status_or_fix_is_one_line(topic, data):
    message = topic.msg_type()
    if topic is contract.PLANT_STATUS:
        message.name, message.message = 'plant', data.draw(st.text(max_size=30))
        message.values = [contract.PLANT_STATUS.message_codec.key_value_type(
            key=data.draw(st.text(max_size=8)), value=data.draw(st.text(max_size=8)))
            for _ in range(data.draw(st.integers(0, 3)))]
    else:
        message.latitude, message.longitude, message.altitude = (
            data.draw(floats) for _ in range(3))
    encoded = topic.message_codec.encode(message)
    assert topic.message_codec.encode(topic.message_codec.decode(encoded)) == encoded
    decoded_or_refused(topic, data.draw(mutated(encoded)))


# ------------------------------------------------------------------ the plant's side
torques = st.tuples(st.integers(-2, 2).map(lambda steps: steps * PERIOD_NS) | stamps_ns
                    | st.integers(-(2 ** 63), 2 ** 63), floats, floats, floats, st.booleans())


@fuzz_settings('messages')
@given(events=st.lists(st.one_of(
    st.tuples(st.just('torque'), torques),
    st.tuples(st.just('ack'), st.integers(-(2 ** 63), 2 ** 63)),
    st.tuples(st.just('guidance'), st.integers(-(2 ** 63), 2 ** 63)),
    st.tuples(st.just('malformed'), st.none())), max_size=30))
def test_the_plant_never_integrates_a_bad_torque_whatever_the_messages_hold(events):
    stepper, output = started(max_abs_torque_Nm=1e6)
    now = START_S
    limit = stepper.config.max_abs_torque_Nm
    for kind, payload in events:
        now += 0.001
        step_stamp = stepper.step * PERIOD_NS
        if kind == 'torque':
            offset_or_stamp, x, y, z, frame_ok = payload
            stamp = step_stamp + offset_or_stamp if abs(offset_or_stamp) <= 2 * PERIOD_NS \
                else offset_or_stamp
            stepper.on_torque_command(stamp, x, y, z, now, frame_ok=frame_ok)
        elif kind == 'ack':
            stepper.on_recorder_ack(payload, now)
        elif kind == 'guidance':
            stepper.on_guidance_command(payload)
        else:
            stepper.on_malformed_message()
        assert np.all(np.isfinite(stepper.model.attitude_rad))
        assert np.all(np.isfinite(stepper.model.body_rate_radps))
    for applied in output.applied():
        assert all(math.isfinite(value) and abs(value) <= limit for value in applied)
    counters = stepper.counters
    assert counters['rejected_malformed'] == sum(kind == 'malformed' for kind, _ in events)
    assert counters['torque_commands_received'] <= sum(kind == 'torque' for kind, _ in events)


def test_a_torque_too_short_for_its_type_is_counted_not_a_crash():
    """Found by the fuzzing: the stamped decoders raised struct.error on bytes shorter than
    their type, out of the plant's raw subscription (a traceback, the plant gone)."""
    encoded = contract.TORQUE_COMMAND.codec.encode(0, 1.0, 2.0, 3.0)
    for cut in (0, 3, 11, 20, len(encoded) - 1):
        with only_refused_with_one_line(cdr.CdrError):
            contract.TORQUE_COMMAND.codec.decode(encoded[:cut])
            raise AssertionError(f'{cut} bytes decoded')


# ------------------------------------------------------------------ the controller's side
PLAUSIBLE = 1e3     # rad, rad/s: far beyond any state the plant publishes (it ends the run)


@fuzz_settings('messages')
@given(name=st.sampled_from(sorted(LAWS)), steps=st.lists(
    st.tuples(*(st.tuples(floats, floats, floats) for _ in range(3))), min_size=1, max_size=5))
def test_a_law_given_any_state_or_command_answers_or_is_a_lost_controller(name, steps):
    """What the controller node does with the fields of its three inputs: the law's step.
    It answers with three numbers (NaN at worst: the plant rejects and counts it), or, for
    a state no plant publishes (non-finite, beyond 1e3), may raise ValueError /
    ArithmeticError: the node ends and the plant acts on a lost controller (docs/design.md
    section 11, "a law that raises is a lost controller"). Any other exception is a bug."""
    law = make_law(name, None, np.reshape(NOMINAL_INERTIA_KGM2, (3, 3)), 0.01)
    for attitude, rate, command in steps:
        values = np.array(attitude + rate + command)
        plausible = bool(np.all(np.isfinite(values)) and np.all(np.abs(values) <= PLAUSIBLE))
        try:
            output = law.step(np.array(attitude), np.array(rate), np.array(command))
        except (ValueError, ArithmeticError):
            assert not plausible, (attitude, rate, command)
            law.reset()
            continue
        assert np.asarray(output.torque_Nm, dtype=float).shape == (3,)
