"""Fuzzing the run directory's formats (docs/reliability.md, "Bad input files"): damaged
copies of one short direct-engine run fed, in-process, to the commands' own ``main``
(``scripts/report.sh``, ``scripts/compare.sh --baseline``).

Every case ends in a success or in one line on stderr with exit 1 or 2, never an uncaught
exception; it changes no input file and writes nothing outside its run directory. A
recording with a damaged byte is never analysed silently: without ``--recover`` it is
refused; with it the loss is said. The budget and seed are tests/fuzzing.py's. The
figures are left out here (``--no-figures``; the golden figure stubbed): they read nothing
the metrics do not, and the long run through the commands draws them
(tests/clients/corrupted_runs.py).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
from unittest import mock

import pytest
from bag_corruption import (
    bag_file,
    copy_run,
    data_section_end,
    flip_bits,
    mcap_regions,
    rewrite_bag,
    tree_digest,
)
from direct_runs import fly_direct, write_scenario
from fuzzing import fuzz_settings
from hypothesis import assume, given
from hypothesis import strategies as st

pytestmark = pytest.mark.xdist_group('fuzz_recordings')

EXIT_CODES = (1, 2)
RECORD_KINDS = ('header', 'chunk', 'chunk_records', 'message_index', 'metadata', 'data_end',
                'schema', 'channel', 'chunk_index', 'statistics', 'summary_offset', 'footer',
                'magic')


class IntactRun(tuple):
    """(run directory, its bag's bytes, the bag's regions); a short repr for hypothesis."""

    def __repr__(self):
        return f'IntactRun({self[0]!r})'


@pytest.fixture(scope='session')
def intact_run(tmp_path_factory):
    """A 1 s direct-engine run with 32 KiB chunks (several to damage) and its bag bytes."""
    root = tmp_path_factory.mktemp('fuzz_fixture')
    scenario = write_scenario(root, 'fuzz', duration_s=1.0)
    run_dir = str(root / 'run')
    fly_direct(scenario, run_dir, recorder_params=('chunk_size_bytes:=32768',))
    with open(bag_file(run_dir), 'rb') as handle:
        data = handle.read()
    return IntactRun((run_dir, data, mcap_regions(data)))


def command(main, argv) -> tuple[int, str]:
    """(exit code, stderr) of a command's ``main`` run in-process."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as stop:
            code = stop.code
    return code, err.getvalue()


def report(run_dir: str, *options) -> tuple[int, str]:
    from rlv_analysis import report as report_command
    return command(report_command.main, [run_dir, '--no-figures', *options])


def golden(run_dir: str, baseline: str) -> tuple[int, str]:
    from rlv_analysis import compare
    from rlv_analysis import golden as golden_module
    with mock.patch.object(golden_module, 'plot_differences', lambda result, path: None):
        return command(compare.main, [run_dir, '--baseline', baseline, '--out',
                                      os.path.join(run_dir, 'compare')])


def assert_one_line_error(code, stderr: str, prog: str, recovering: bool = False) -> str:
    """One line of error; with --recover the line saying what was lost may precede it."""
    lines = [line for line in stderr.strip().splitlines()
             if not (recovering and 'recovered:' in line)]
    assert code in EXIT_CODES and len(lines) == 1 and lines[0].startswith(f'{prog}: error: '), \
        (code, stderr)
    return lines[0]


class Case:
    """A copy of the run in a directory of its own; what it held before the commands ran."""

    def __init__(self, intact_run):
        self.root = tempfile.mkdtemp(prefix='fuzz_case_')
        self.run_dir = copy_run(intact_run[0], os.path.join(self.root, 'run'))
        self.baseline = intact_run[0]

    def write(self, relative: str, data: bytes) -> None:
        with open(os.path.join(self.run_dir, relative), 'wb') as handle:
            handle.write(data)

    def __enter__(self):
        return self

    def snapshot(self) -> None:
        self.before = tree_digest(self.run_dir)
        self.baseline_before = tree_digest(self.baseline)

    def check_untouched(self, reported: bool) -> None:
        """No input changed (summary.json is the report's to rewrite once it succeeds) and
        nothing written beside the run directory."""
        after = tree_digest(self.run_dir)
        for name, digest in self.before.items():
            if reported and name == 'summary.json':
                continue
            assert after.get(name) == digest, f'{name} changed'
        assert os.listdir(self.root) == ['run']
        assert tree_digest(self.baseline) == self.baseline_before

    def __exit__(self, *exc):
        shutil.rmtree(self.root)


def strict_commands_refuse(case: Case) -> list[str]:
    """report and compare --baseline on a damaged bag: each one line, exit 1 / 2."""
    case.snapshot()
    lines = [assert_one_line_error(*report(case.run_dir), 'report'),
             assert_one_line_error(*golden(case.run_dir, case.baseline), 'compare')]
    case.check_untouched(reported=False)
    return lines


# ----------------------------------------------------------------- MCAP: truncation

@fuzz_settings('mcap_truncation')
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_a_truncated_bag_is_refused_in_one_line_and_recovered_with_its_loss_said(
        intact_run, fraction):
    _, data, _ = intact_run
    cut = int(fraction * len(data))
    with Case(intact_run) as case:
        case.write('bag/bag_0.mcap', data[:cut])
        lines = strict_commands_refuse(case)
        assert 'not finalized' in lines[0] or 'not an MCAP' in lines[0] or \
            'corrupt recording' in lines[0], lines[0]
        case.snapshot()
        code, stderr = report(case.run_dir, '--recover')
        if code == 0:
            # A cut inside a record of the data section says what it lost; one at a record
            # boundary or in the summary has nothing to say (the data section is read to
            # where it ends, as after a killed recorder).
            recovered = [line for line in stderr.splitlines() if 'recovered:' in line]
            assert len(stderr.strip().splitlines()) == len(recovered) <= 1, stderr
            boundary = any(region.end == cut for region in intact_run[2])
            assert recovered or boundary or cut > data_section_end(intact_run[2]), \
                (cut, stderr)
        else:
            assert_one_line_error(code, stderr, 'report', recovering=True)
        case.check_untouched(reported=code == 0)


# ----------------------------------------------------------------- MCAP: bit flips

@st.composite
def bit_flips(draw, regions):
    """1..16 distinct bits flipped inside the records of one kind of the MCAP."""
    kind = draw(st.sampled_from([k for k in RECORD_KINDS
                                 if any(r.kind == k for r in regions)]))
    spans = [region for region in regions if region.kind == kind]
    span = draw(st.sampled_from(spans))
    positions = draw(st.sets(st.integers(8 * span.start, 8 * span.end - 1), min_size=1,
                             max_size=16))
    return span, sorted(positions)


@fuzz_settings('mcap_bit_flips')
@given(data=st.data())
def test_a_bag_with_flipped_bits_is_named_corrupt_and_recover_says_what_it_lost(
        intact_run, data):
    run_dir, intact, regions = intact_run
    span, positions = data.draw(bit_flips(regions))
    with Case(intact_run) as case:
        case.write('bag/bag_0.mcap', flip_bits(intact, positions))
        line = strict_commands_refuse(case)[0]
        if span.kind == 'chunk_records':
            # The chunk's CRC, or a record in it that cannot be framed: with its offset.
            assert 'corrupt recording at byte' in line, line
        case.snapshot()
        code, stderr = report(case.run_dir, '--recover')
        if code == 0:
            said = [text for text in stderr.splitlines() if 'recovered:' in text]
            # Only the file's tail (footer, closing magic) may go unsaid: losing it makes
            # the file unfinalized, and the data section is read, every CRC in it checked.
            assert said or span.in_summary and span.kind in ('footer', 'magic'), \
                (span, stderr)
        else:
            assert_one_line_error(code, stderr, 'report', recovering=True)
        case.check_untouched(reported=code == 0)


# ----------------------------------------------------------------- MCAP: schema, channels

ANALYSED_TOPICS = ('/rlv/attitude', '/rlv/body_rate', '/rlv/guidance/command',
                   '/rlv/torque_command', '/rlv/applied_torque', '/rlv/plant/status',
                   '/rlv/controller/rate_command', '/rlv/disturbance_torque')
TYPE_NAMES = ('geometry_msgs/msg/Vector3', 'geometry_msgs/msg/Vector3Stamped',
              'geometry_msgs/msg/WrenchStamped', 'diagnostic_msgs/msg/DiagnosticStatus',
              'std_msgs/msg/String', '')


@fuzz_settings('mcap_schema')
@given(topic=st.sampled_from(ANALYSED_TOPICS),
       schema_name=st.sampled_from(TYPE_NAMES) | st.text(max_size=40),
       encoding=st.sampled_from(('cdr', 'json', 'protobuf', '')))
def test_a_topic_recorded_with_another_type_is_refused_in_one_line(
        intact_run, topic, schema_name, encoding):
    from rlv_common import contract
    expected = next(t for t in contract.RECORDED_TOPICS if t.name == topic).type_name
    assume((schema_name, encoding) != (expected, 'cdr'))
    with Case(intact_run) as case:
        rewrite_bag(bag_file(intact_run[0]), bag_file(case.run_dir),
                    schema_names={topic: schema_name}, encodings={topic: encoding})
        line = strict_commands_refuse(case)[0]
        assert topic in line and 'the contract says' in line, line


@fuzz_settings('mcap_foreign_channels')
@given(channels=st.lists(st.tuples(
    st.text(min_size=1, max_size=30).map(lambda name: '/foreign/' + name),
    st.sampled_from(TYPE_NAMES) | st.text(max_size=30),
    st.sampled_from(('cdr', 'json', '')),
    st.lists(st.binary(max_size=64), max_size=4)), min_size=1, max_size=4))
def test_foreign_channels_are_left_alone_and_the_run_reads_as_before(intact_run, channels):
    with Case(intact_run) as case:
        rewrite_bag(bag_file(intact_run[0]), bag_file(case.run_dir), foreign=channels)
        case.snapshot()
        # Both commands read the bag through load_run; the golden comparison also proves
        # every signal as the intact run's, sample by sample.
        code, stderr = golden(case.run_dir, case.baseline)
        assert code == 0, stderr
        case.check_untouched(reported=False)


# ----------------------------------------------------------------- the run directory's files

def mutations(original: bytes):
    """Damaged versions of a text file: cut, bytes replaced, or any bytes at all."""
    cut = st.integers(0, len(original)).map(lambda n: original[:n])
    replaced = st.lists(st.tuples(st.integers(0, max(len(original) - 1, 0)),
                                  st.integers(0, 255)), min_size=1, max_size=8).map(
        lambda changes: _replaced(original, changes))
    return cut | replaced | st.binary(max_size=256)


def _replaced(original: bytes, changes) -> bytes:
    damaged = bytearray(original)
    for position, value in changes:
        damaged[position] = value
    return bytes(damaged)


def json_documents(original: dict):
    """settings.json / summary.json with keys dropped, added or given other values."""
    values = st.recursive(st.none() | st.booleans() | st.floats() | st.integers()
                          | st.text(max_size=10),
                          lambda inner: st.lists(inner, max_size=3)
                          | st.dictionaries(st.text(max_size=8), inner, max_size=3),
                          max_leaves=8)
    keys = sorted(original)
    return st.tuples(st.sets(st.sampled_from(keys), max_size=3),
                     st.dictionaries(st.sampled_from(keys) | st.text(max_size=8), values,
                                     max_size=3)).map(
        lambda change: json.dumps({**{k: v for k, v in original.items()
                                      if k not in change[0]}, **change[1]}).encode())


def _file_bytes(run_dir: str, relative: str) -> bytes:
    with open(os.path.join(run_dir, relative), 'rb') as handle:
        return handle.read()


def run_file_case(intact_run, relative: str, damaged: bytes, compare: bool) -> None:
    """One damaged run file: the report (and with ``compare`` the golden comparison, which
    reads the file for more than the report does) ends in success or one line."""
    with Case(intact_run) as case:
        case.write(relative, damaged)
        case.snapshot()
        code, stderr = report(case.run_dir)
        if code != 0:
            assert_one_line_error(code, stderr, 'report')
        reported = code == 0
        if compare:
            code, stderr = golden(case.run_dir, case.baseline)
            if code != 0:
                assert_one_line_error(code, stderr, 'compare')
        case.check_untouched(reported=reported)


@fuzz_settings('metadata_yaml')
@given(data=st.data())
def test_a_damaged_metadata_yaml_is_read_past_or_refused_in_one_line(intact_run, data):
    original = _file_bytes(intact_run[0], 'bag/metadata.yaml')
    # Only find_mcap reads it (a listed file that exists, else the directory's .mcap).
    run_file_case(intact_run, 'bag/metadata.yaml', data.draw(mutations(original)),
                  compare=False)


@fuzz_settings('settings_json')
@given(data=st.data())
def test_a_damaged_settings_json_is_refused_in_one_line(intact_run, data):
    original = _file_bytes(intact_run[0], 'settings.json')
    damaged = data.draw(mutations(original) | json_documents(json.loads(original)))
    run_file_case(intact_run, 'settings.json', damaged, compare=True)


@fuzz_settings('summary_json')
@given(data=st.data())
def test_a_damaged_summary_json_is_rewritten_or_refused_in_one_line(intact_run, data):
    original = _file_bytes(intact_run[0], 'summary.json')
    damaged = data.draw(mutations(original) | json_documents(json.loads(original)))
    # The golden comparison does not look at summary.json.
    run_file_case(intact_run, 'summary.json', damaged, compare=False)
