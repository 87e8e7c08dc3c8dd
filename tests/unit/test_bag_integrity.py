"""A bag's integrity as the reader checks it (docs/reliability.md, "CRC checking and
--recover"): the writer's CRCs, a damaged chunk named by its byte, time range and topics, the
intact chunks read with --recover and the loss counted, a record without a CRC that does not
decode named by its byte. What a chunk holds is read here with the mcap library itself."""

from __future__ import annotations

import os
import shutil
import zlib

import pytest
from bag_corruption import bag_file, copy_run, flip_bits, mcap_regions, rewrite_bag
from direct_runs import fly_direct, write_scenario

pytestmark = pytest.mark.xdist_group('bag_integrity')


@pytest.fixture(scope='session')
def small_run(tmp_path_factory):
    """A 1 s direct-engine run in 32 KiB chunks."""
    root = tmp_path_factory.mktemp('integrity')
    run_dir = str(root / 'run')
    fly_direct(write_scenario(root, 'integrity', duration_s=1.0), run_dir,
               recorder_params=('chunk_size_bytes:=32768',))
    return run_dir


def chunks_of(path: str) -> list[dict]:
    """Per chunk, in file order: its record's byte, time range and messages (topic,
    log time, data), by the mcap library."""
    from mcap.reader import make_reader
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
        offsets = sorted(index.chunk_start_offset for index in summary.chunk_indexes)
        stream.seek(0)
        chunks = [record for record in StreamReader(stream, emit_chunks=True).records
                  if isinstance(record, Chunk)]
    return [{'offset': offset, 'start': chunk.message_start_time, 'end': chunk.message_end_time,
             'messages': [(summary.channels[m.channel_id].topic, m.log_time, m.data)
                          for m in breakup_chunk(chunk) if isinstance(m, Message)]}
            for offset, chunk in zip(offsets, chunks)]


def damaged_copy(run_dir: str, tmp_path, chunk_number: int) -> str:
    """A copy with one bit flipped in the middle of the records of the n-th chunk."""
    copy = copy_run(run_dir, str(tmp_path / f'copy{chunk_number}'))
    with open(bag_file(copy), 'rb') as handle:
        data = handle.read()
    records = [r for r in mcap_regions(data) if r.kind == 'chunk_records'][chunk_number]
    with open(bag_file(copy), 'wb') as handle:
        handle.write(flip_bits(data, [4 * (records.start + records.end)]))
    return copy


def test_the_writer_writes_the_chunk_data_section_and_summary_crcs(small_run):
    from mcap.records import Chunk, DataEnd, Footer
    from mcap.stream_reader import StreamReader
    with open(bag_file(small_run), 'rb') as handle:
        data = handle.read()
    regions = mcap_regions(data)
    data_end = next(r.start for r in regions if r.kind == 'data_end')
    with open(bag_file(small_run), 'rb') as stream:
        records = list(StreamReader(stream, emit_chunks=True).records)
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert len(chunks) > 3
    assert all(c.uncompressed_crc == zlib.crc32(c.data) != 0 for c in chunks)
    assert next(r for r in records if isinstance(r, DataEnd)).data_section_crc == \
        zlib.crc32(data[:data_end])
    assert next(r for r in records if isinstance(r, Footer)).summary_crc != 0


def test_a_damaged_chunk_is_named_by_its_byte_its_time_range_and_its_topics(small_run,
                                                                          tmp_path):
    from rlv_recording.bag_reader import CorruptRecording, iter_raw_messages
    chunks = chunks_of(bag_file(small_run))
    number = len(chunks) // 2
    copy = damaged_copy(small_run, tmp_path, number)
    with pytest.raises(CorruptRecording) as caught:
        for _ in iter_raw_messages(copy):
            pass
    chunk = chunks[number]
    error = caught.value
    assert error.offset == chunk['offset'] and 'fails its CRC' in str(error)
    assert set(error.topics) == {topic for topic, _, _ in chunk['messages']}
    assert f"t = {chunk['start'] / 1e9:.3f} to {chunk['end'] / 1e9:.3f} s" in str(error)
    assert len(str(error).splitlines()) == 1


def test_recover_reads_every_intact_chunk_and_counts_what_it_lost(small_run, tmp_path):
    from rlv_recording.bag_reader import iter_messages, loss_line
    chunks = chunks_of(bag_file(small_run))
    number = 1
    copy = damaged_copy(small_run, tmp_path, number)
    heard = []
    read = [(channel.topic, message.log_time, message.data) for channel, message in
            iter_messages(copy, recover=True, on_loss=lambda path, losses: heard.append(losses))]
    assert read == [m for i, chunk in enumerate(chunks) if i != number
                    for m in chunk['messages']]
    [losses] = heard
    lost = chunks[number]
    assert [(loss.offset, loss.messages, loss.start_ns, loss.end_ns) for loss in losses] == \
        [(lost['offset'], len(lost['messages']), lost['start'], lost['end'])]
    line = loss_line(bag_file(copy), losses)
    assert f"{len(lost['messages'])} messages lost (t = {lost['start'] / 1e9:.3f}.." in line


def test_report_recover_of_a_damaged_run_says_so_on_stderr_and_in_its_report(small_run,
                                                                            tmp_path, capsys):
    import json

    from rlv_analysis.report import main
    copy = damaged_copy(small_run, tmp_path, 2)
    assert main([copy, '--no-figures']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'corrupt recording' in err[0] and '--recover' in err[0]
    assert main([copy, '--no-figures', '--recover']) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if 'recovered:' in line]
    assert len(said) == 1 and 'messages lost' in said[0]
    with open(os.path.join(copy, 'summary.json'), encoding='utf-8') as handle:
        assert json.load(handle)['recovery'] == said[0]
    with open(os.path.join(copy, 'report.md'), encoding='utf-8') as handle:
        assert said[0] in handle.read()


def test_a_record_without_a_crc_that_does_not_decode_is_named_by_its_byte(small_run,
                                                                         tmp_path, capsys):
    from rlv_recording.bag_reader import CorruptRecording

    from rlv_analysis.report import main
    from rlv_analysis.run_record import load_run
    copy = copy_run(small_run, str(tmp_path / 'nocrc'))
    rewrite_bag(bag_file(small_run), bag_file(copy), crcs=False)
    with open(bag_file(copy), 'rb') as handle:
        data = bytearray(handle.read())
    # An attitude message's CDR: its frame id's length made absurd (12 bytes in, after the
    # encapsulation and the stamp); the message record starts 9 + 22 bytes before its data.
    chunk = chunks_of(bag_file(copy))[1]
    _, _, payload = next(m for m in chunk['messages'] if m[0] == '/rlv/attitude')
    at = data.index(payload)
    data[at + 12:at + 16] = (10 ** 6).to_bytes(4, 'little')
    with open(bag_file(copy), 'wb') as handle:
        handle.write(bytes(data))
    with pytest.raises(CorruptRecording) as caught:
        load_run(copy)
    assert caught.value.offset == at - 31 and '/rlv/attitude' in str(caught.value)
    assert main([copy, '--no-figures']) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f'at byte {at - 31}' in err[0]


def test_the_replay_reads_through_the_checks(small_run, tmp_path):
    from rlv_recording.bag_reader import CorruptRecording
    from rlv_recording.playback import load_recording
    intact = load_recording(small_run, None)
    copy = damaged_copy(small_run, tmp_path, 1)
    with pytest.raises(CorruptRecording):
        load_recording(copy, None)
    recovered = load_recording(copy, None, recover=True)
    assert 0 < len(recovered.messages) < len(intact.messages)
    shutil.rmtree(copy)
