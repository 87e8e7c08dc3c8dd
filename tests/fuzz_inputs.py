"""What every fuzz case of the input formats checks (tests/unit/test_fuzz_*.py), and the
generators they share: structured-but-wrong YAML values and byte mutations of the shipped
files. The budget (seed, cases, deadline) is tests/fuzzing.py's."""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile

from hypothesis import event
from hypothesis import strategies as st
from hypothesis.control import currently_in_test_context

# YAML-able values of every kind a wrong file holds: wrong types, NaN / inf, huge and tiny
# numbers, unicode, empty and nested containers.
SCALARS = st.one_of(
    st.none(), st.booleans(),
    st.integers(min_value=-(2 ** 70), max_value=2 ** 70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, -1, 1e308, -1e308, 5e-324, 1e-300, 2 ** 63, -(2 ** 63)]),
    st.text(max_size=20),
    st.sampled_from(['', 'nan', 'inf', '1e999', '../x', '/etc/passwd', 'π', '\u202e',
                     'none', 'true', '0x10', '1_000']))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=8)


@st.composite
def mutated(draw, original: bytes, max_edits: int = 4) -> bytes:
    """``original`` with a few byte-level edits: flips, insertions, deletions, truncation,
    a duplicated or dropped line."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, max_edits))):
        kind = draw(st.sampled_from(('flip', 'insert', 'delete', 'truncate', 'line')))
        at = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == 'flip' and data:
            data[at] ^= draw(st.integers(1, 255))
        elif kind == 'insert':
            data[at:at] = draw(st.binary(min_size=1, max_size=8) | st.sampled_from(
                [b'\n', b',', b':', b' ', b'-', b'\x00', b'nan', b'1e999', b'\xff\xfe',
                 b'{', b'[', b'"', b"'", b'#', b'&a', b'*a', b'!!python/object:os.system']))
        elif kind == 'delete' and data:
            del data[at:at + draw(st.integers(1, 16))]
        elif kind == 'truncate':
            del data[at:]
        elif kind == 'line':
            lines = bytes(data).split(b'\n')
            index = draw(st.integers(0, len(lines) - 1))
            if draw(st.booleans()):
                lines.insert(index, lines[index])
            else:
                del lines[index]
            data = bytearray(b'\n'.join(lines))
    return bytes(data)


@contextlib.contextmanager
def case_directory():
    """A fresh directory for one case, also the working directory: a relative write lands
    there (a fixture would be shared by every case of a test)."""
    with tempfile.TemporaryDirectory(prefix='rlv-fuzz-') as directory, \
            contextlib.chdir(directory):
        yield directory


def digest(path) -> str:
    with open(path, 'rb') as handle:
        return hashlib.sha256(handle.read()).hexdigest()


def tree(directory) -> dict[str, str]:
    """Every file under ``directory`` and its content's hash."""
    return {os.path.relpath(os.path.join(parent, name), directory):
            digest(os.path.join(parent, name))
            for parent, _, files in os.walk(directory) for name in files}


def assert_one_line(error: BaseException) -> str:
    text = str(error)
    assert text.strip(), f'{type(error).__name__} with no message'
    assert '\n' not in text and '\r' not in text, f'{type(error).__name__}: {text!r}'
    return text


@contextlib.contextmanager
def only_refused_with_one_line(*errors: type[BaseException]):
    """The block succeeds or raises one of ``errors`` whose message is one line; anything
    else (another exception type, a traceback the user would see) fails the case."""
    try:
        yield
    except errors as error:
        assert_one_line(error)
        outcome('refused')
    else:
        outcome('accepted')


def outcome(name: str) -> None:
    """Counted by --hypothesis-show-statistics: how many cases got through."""
    if currently_in_test_context():
        event(name)


@contextlib.contextmanager
def nothing_written_but(directory, *allowed: str):
    """Around a case: ``directory`` holds afterwards exactly what it held, its files
    unchanged (the input included), apart from the paths ``allowed`` (relative)."""
    def kept(files):
        return {name: value for name, value in files.items() if not name.startswith(allowed)}
    before = kept(tree(directory))
    yield
    assert kept(tree(directory)) == before
