# Copyright 2026 chase_planner developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Damaged bags: never a traceback; it works, or exit 2 with one line saying what is wrong.

Copies of the committed sample bags are damaged (:mod:`chase_planner.bench.badbags`) and given
to every entry point that reads a bag. The CRCs MCAP carries are checked, so a bit flip is not
"already a valid bag", and a repair keeps every chunk whose CRC checks.
"""

import hashlib
import json
from pathlib import Path
import shutil
import struct
import subprocess
import sys
from typing import Dict, List, Tuple
import zlib

from chase_planner import cli
from chase_planner.bench.badbags import BYTE_KINDS, crc_copy, fuzz_bags, KINDS
from chase_planner.io.bag import bag_topics, BagError, BagMessage, BagWriter, check_mcap
from chase_planner.io.bag import read_messages, repair_bag, typestore
from chase_planner.io.run import load_run
import pytest

BAGS = Path(__file__).resolve().parent.parent / 'bags'
#: the smallest committed sample: 3 chunks, 50 messages
SMALL = BAGS / 'enclosure-iterative_recovery'
PENDULUM = BAGS / 'pendulum-shortest_leap'


def _digests() -> Dict[str, str]:
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest()
            for bag in (SMALL, PENDULUM) for p in sorted(bag.iterdir())}


def _records(data: bytes) -> List[Tuple[int, int, int]]:
    """Return (opcode, start, end) of the top-level records of an intact MCAP file."""
    out, pos = [], 8
    while pos < len(data) - 8:
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        out.append((data[pos], pos, pos + 9 + length))
        pos += 9 + length
    return out


def _chunk_payload(data: bytes, start: int) -> Tuple[int, int]:
    """Return where the records of the chunk record at ``start`` lie in the file."""
    (clen,) = struct.unpack_from('<I', data, start + 9 + 28)
    (size,) = struct.unpack_from('<Q', data, start + 9 + 32 + clen)
    return start + 9 + 40 + clen, start + 9 + 40 + clen + size


def _flip(path: Path, at: int, bit: int = 3) -> None:
    data = bytearray(path.read_bytes())
    data[at] ^= 1 << bit
    path.write_bytes(bytes(data))


def _chunked_copy(src: Path, dst: Path, per_chunk: int = 10) -> List[BagMessage]:
    """Copy a bag with :class:`BagWriter`, a chunk every ``per_chunk`` messages."""
    conns = bag_topics(src)
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    msgs = list(read_messages(src))
    for i, m in enumerate(msgs, 1):
        w.write(out[m.topic], m.timestamp, m.data)
        if i % per_chunk == 0:
            w.flush()
    w.close()
    return msgs


def _main(argv: List[str], capsys) -> Tuple[int, str, str]:
    code = cli.main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _strict(word: str) -> None:
    """Refuse what strict JSON parsers refuse (json.loads takes Infinity and NaN otherwise)."""
    raise ValueError(f'{word} is not JSON')


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: '), err
    return lines[0]


# -- the fuzzer ---------------------------------------------------------------------------------

def test_damaged_copies_of_a_sample_keep_the_contract(tmp_path):
    """Every kind of damage once, and the byte damage again on a copy with every MCAP CRC."""
    before = _digests()
    (tmp_path / 'plain').mkdir()
    (tmp_path / 'crc').mkdir()
    plain = fuzz_bags([SMALL], tmp_path / 'plain', len(KINDS), seed=15, main=cli.main,
                      crcs=(False,))
    crc = fuzz_bags([SMALL], tmp_path / 'crc', len(BYTE_KINDS), seed=15, main=cli.main,
                    crcs=(True,), kinds=BYTE_KINDS)
    assert (plain.variants, crc.variants) == (len(KINDS), len(BYTE_KINDS)) == (18, 10)
    assert plain.runs == 7 * plain.variants
    assert plain.tracebacks == crc.tracebacks == 0
    assert plain.violations == () and crc.violations == ()
    assert plain.codes.get(0) and plain.codes.get(2)    # some work, some are refused
    assert _digests() == before                         # the samples are only read


# -- the failures seen: each a traceback or a false "valid" before ----------------------------

def test_an_mcap_cut_to_its_magic_is_one_line_in_a_real_process(tmp_path):
    bag = tmp_path / 'cut'
    shutil.copytree(SMALL, bag)
    mcap = next(bag.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:8])
    for argv in (['replay', str(bag)], ['plot', str(bag), '-o', str(tmp_path / 'a.png')]):
        p = subprocess.run([sys.executable, '-m', 'chase_planner.cli', *argv],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and 'Traceback' not in p.stderr, p.stderr
        line = _one_error_line(p.stderr)
        assert str(mcap) in line and 'without its footer' in line
        assert f'chase bag-repair {bag}' in line
    with pytest.raises(BagError, match='without its footer'):
        load_run(bag)


def test_an_mcap_cut_to_nothing_is_one_line(tmp_path, capsys):
    bag = tmp_path / 'empty'
    shutil.copytree(SMALL, bag)
    next(bag.glob('*.mcap')).write_bytes(b'')
    code, _, err = _main(['replay', str(bag)], capsys)
    assert code == 2 and 'empty (0 bytes)' in _one_error_line(err)
    with pytest.raises(BagError, match='empty'):
        list(read_messages(bag))


def test_random_bytes_in_metadata_yaml_and_the_repair(tmp_path, capsys):
    bag = tmp_path / 'meta'
    shutil.copytree(SMALL, bag)
    (bag / 'metadata.yaml').write_bytes(bytes(range(256)) * 4)
    for argv in (['replay', str(bag)], ['plot', str(bag), '-o', str(tmp_path / 'a.png')]):
        code, _, err = _main(argv, capsys)
        line = _one_error_line(err)
        assert code == 2 and 'metadata.yaml: not UTF-8 text' in line and 'bag-repair' in line
    with pytest.raises(BagError, match='UTF-8'):
        load_run(bag)
    code, out, _ = _main(['bag-repair', str(bag)], capsys)
    assert code == 0 and 'repaired, 50 messages on 8 topics' in out
    code, out, _ = _main(['replay', str(bag)], capsys)   # metadata.yaml is written anew
    assert code == 0 and json.loads(out)['reproduced'] is True


@pytest.mark.parametrize('text', ['rosbag2_bagfile_information: [\n', '[' * 600 + ']' * 600,
                                  '- 1\n- 2\n', 'rosbag2_bagfile_information: {version: x}\n'])
def test_invalid_or_misshapen_metadata_yaml_is_one_line(tmp_path, capsys, text):
    bag = tmp_path / 'meta'
    shutil.copytree(SMALL, bag)
    (bag / 'metadata.yaml').write_text(text)
    code, _, err = _main(['replay', str(bag)], capsys)
    line = _one_error_line(err)
    assert code == 2 and 'metadata.yaml' in line
    # the line names the bag twice: its own words are held to what < 400 left them beside the
    # 67 characters of the bag's path in a serial run (/tmp/pytest-of-root/pytest-248/...); the
    # path grows with pytest's run counter and under pytest-xdist (.../popen-gw0/...)
    assert len(line.replace(str(bag), '')) < 400 - 2 * 67
    code, out, _ = _main(['bag-repair', str(bag)], capsys)
    assert code == 0 and 'repaired' in out


def test_metadata_yaml_that_disagrees_with_the_mcap_is_not_valid(tmp_path, capsys):
    bag = tmp_path / 'meta'
    shutil.copytree(SMALL, bag)
    meta = bag / 'metadata.yaml'
    meta.write_text(meta.read_text().replace('message_count: 13', 'message_count: 14', 1))
    with pytest.raises(BagError, match='messages, the .mcap file'):
        load_run(bag)
    code, out, _ = _main(['bag-repair', str(bag)], capsys)
    assert code == 0 and 'already a valid bag' not in out


def test_messages_that_do_not_decode_are_skipped_and_counted(tmp_path, capsys):
    """A bit flip that breaks a message's CDR: skipped and counted, no SerdeError."""
    bag = tmp_path / 'cdr'
    conns = bag_topics(PENDULUM)
    w = BagWriter(bag)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    broken = 0
    for m in read_messages(PENDULUM):
        data = m.data
        if m.topic == '/target/pose' and broken < 2:
            data, broken = data[:12], broken + 1
        w.write(out[m.topic], m.timestamp, data)
    w.close()
    bad = next(m for m in read_messages(bag) if m.topic == '/target/pose')
    with pytest.raises(BagError, match='does not decode as geometry_msgs/msg/PoseStamped') as e:
        bad.decode()
    assert '\n' not in str(e.value)
    run = load_run(bag)
    assert run.skipped == 2
    assert len(run.targets) == len(load_run(PENDULUM).targets) - 2
    assert run.notes == ['2 message(s) skipped: their CDR does not decode (/target/pose: 2)']
    code, out, err = _main(['replay', str(bag)], capsys)
    assert code in (0, 1) and 'Traceback' not in err
    assert json.loads(out)['notes'][0] == run.notes[0]
    code, out, err = _main(['plot', str(bag), '-o', str(tmp_path / 'p.png')], capsys)
    assert code == 0 and (tmp_path / 'p.png').is_file()
    assert err.strip() == f'note: {run.notes[0]}'


@pytest.mark.parametrize('x', [float('nan'), float('inf'), 1e300])
def test_a_recorded_command_that_is_no_position_deviates(tmp_path, capsys, x):
    """Replay neither crashes on it nor resyncs to it: it is an infinite deviation."""
    bag = tmp_path / 'cmd'
    conns = bag_topics(SMALL)
    w = BagWriter(bag)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    k = 0
    for m in read_messages(SMALL):
        data = m.data
        if m.topic == '/chaser/cmd_pose':
            k += 1
            if k in (1, 5):
                msg = m.decode()
                msg.pose.position.x = x
                data = bytes(typestore().serialize_cdr(msg, m.msgtype))
        w.write(out[m.topic], m.timestamp, data)
    w.close()
    code, out, err = _main(['replay', str(bag)], capsys)
    line = json.loads(out, parse_constant=_strict)      # strict JSON: no Infinity, no NaN
    assert code == 1 and line['reproduced'] is False and 'Traceback' not in err
    assert line['max_deviation'] is None and line['at_tick'] == 1      # null: infinite
    assert line['resynced_ticks'] == []
    assert any(n.startswith('tick(s) 1, 5: the recorded cmd_pose is not a usable position')
               for n in line['notes'])


def test_chase_params_that_are_not_json(tmp_path, capsys):
    from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

    bag = tmp_path / 'params'
    conns = bag_topics(SMALL)
    w = BagWriter(bag)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    for m in read_messages(SMALL):
        data = m.data
        if m.topic == '/chase/params':
            data = bytes(typestore().serialize_cdr(String(data='{"chaser_sp'),
                                                   'std_msgs/msg/String'))
        w.write(out[m.topic], m.timestamp, data)
    w.close()
    run = load_run(bag)
    assert run.params is None
    assert run.notes == ['a chase/params message is not a JSON object: ignored']
    code, _, err = _main(['replay', str(bag)], capsys)
    assert code == 2 and 'no usable chase/params' in _one_error_line(err)


@pytest.mark.parametrize('profile', ['', 'json'])
@pytest.mark.parametrize('with_metadata', [True, False])
def test_an_mcap_of_json_messages_is_not_a_ros_bag(tmp_path, capsys, profile, with_metadata):
    from mcap.writer import Writer

    bag = tmp_path / 'json'
    shutil.copytree(SMALL, bag)
    mcap = next(bag.glob('*.mcap'))
    with mcap.open('wb') as f:
        w = Writer(f)
        w.start(profile=profile)
        schema = w.register_schema('Pose', 'jsonschema', b'{"type": "object"}')
        chan = w.register_channel('/chaser/cmd_pose', 'json', schema)
        for k in range(5):
            w.add_message(chan, k, json.dumps({'x': k}).encode(), k)
        w.finish()
    if not with_metadata:
        (bag / 'metadata.yaml').unlink()
    for argv in (['bag-repair', str(bag)], ['bag-repair', str(bag), '-o', str(tmp_path / 'o')],
                 ['replay', str(bag)]):
        code, _, err = _main(argv, capsys)
        line = _one_error_line(err)
        assert code == 2 and ('not a ROS 2 bag' in line or 'no metadata.yaml' in line), line
    with pytest.raises(BagError, match='not a ROS 2 bag'):
        repair_bag(bag)
    assert not (tmp_path / 'o').exists()


def test_an_unknown_message_type(tmp_path, capsys):
    conns = bag_topics(SMALL)

    def copy(dst: Path, odd: str) -> None:
        w = BagWriter(dst)
        out = {}
        for t, c in conns.items():
            if t == odd:
                out[t] = w.add_topic(t, 'foo_msgs/msg/Bar', msgdef='int32 x',
                                     rihs01='RIHS01_' + '0' * 64)
            else:
                out[t] = w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles)
        for m in read_messages(SMALL):
            w.write(out[m.topic], m.timestamp, m.data)
        if odd not in conns:
            conn = w.add_topic(odd, 'foo_msgs/msg/Bar', msgdef='int32 x',
                               rihs01='RIHS01_' + '0' * 64)
            w.write(conn, 1, b'\x00\x01\x00\x00\x05\x00\x00\x00')
        w.close()

    copy(tmp_path / 'cmd', '/chaser/cmd_pose')
    code, _, err = _main(['replay', str(tmp_path / 'cmd')], capsys)
    assert code == 2
    assert 'of type foo_msgs/msg/Bar, not geometry_msgs/msg/PoseStamped' in _one_error_line(err)
    copy(tmp_path / 'extra', '/extra')
    code, out, _ = _main(['replay', str(tmp_path / 'extra')], capsys)
    assert code == 0 and json.loads(out)['reproduced'] is True
    extra = next(m for m in read_messages(tmp_path / 'extra') if m.topic == '/extra')
    with pytest.raises(BagError, match='not a ROS 2 Jazzy message type'):
        extra.decode()
    code, out, _ = _main(['bag-repair', str(tmp_path / 'extra')], capsys)
    assert code == 0 and 'already a valid bag' in out


@pytest.mark.parametrize('what', ['empty directory', 'a file', 'a directory named .mcap',
                                  'missing'])
def test_paths_that_are_no_bag(tmp_path, capsys, what):
    path = tmp_path / 'x'
    if what == 'empty directory':
        path.mkdir()
    elif what == 'a file':
        path.write_bytes(b'\x00' * 100)
    elif what == 'a directory named .mcap':
        shutil.copytree(SMALL, path)
        mcap = next(path.glob('*.mcap'))
        mcap.unlink()
        mcap.mkdir()
    for argv in (['replay', str(path)], ['plot', str(path), '-o', str(tmp_path / 'a.png')],
                 ['bag-repair', str(path)], ['bag-repair', str(path), '-o', str(tmp_path / 'o')]):
        code, _, err = _main(argv, capsys)
        assert code == 2 and str(path) in _one_error_line(err), (argv, err)


# -- CRCs ---------------------------------------------------------------------------------------

def test_the_writer_writes_chunk_and_summary_crcs(tmp_path):
    from mcap.stream_reader import StreamReader

    msgs = _chunked_copy(SMALL, tmp_path / 'bag')
    mcap = tmp_path / 'bag' / 'bag.mcap'
    data = mcap.read_bytes()
    chunks = [(s, e) for op, s, e in _records(data) if op == 0x06]
    assert len(chunks) == 5
    for start, _ in chunks:
        (crc,) = struct.unpack_from('<I', data, start + 9 + 24)
        a, b = _chunk_payload(data, start)
        assert crc == zlib.crc32(data[a:b]) != 0
    footer = len(data) - 8 - 29
    (summary_start,) = struct.unpack_from('<Q', data, footer + 9)
    (summary_crc,) = struct.unpack_from('<I', data, footer + 9 + 16)
    assert summary_crc == zlib.crc32(data[summary_start:footer + 9 + 16]) != 0
    with mcap.open('rb') as f:    # the mcap library validates them too
        assert sum(1 for _ in StreamReader(f, validate_crcs=True).records) > len(msgs)
    check = check_mcap(mcap)
    assert check.ok and check.chunks == check.crc_chunks == 5


def test_a_bit_flip_in_any_chunk_is_found_and_repair_keeps_the_other_chunks(tmp_path, capsys):
    """A bit flip in a chunk's data was "already a valid bag" for bag-repair; not any more."""
    src = tmp_path / 'src'
    msgs = _chunked_copy(SMALL, src)
    data = (src / 'src.mcap').read_bytes()
    chunks = [s for op, s, _ in _records(data) if op == 0x06]
    for k, start in enumerate(chunks):
        bag = tmp_path / f'flip{k}'
        shutil.copytree(src, bag)
        mcap = next(bag.glob('*.mcap'))
        a, b = _chunk_payload(data, start)
        _flip(mcap, (a + b) // 2)
        check = check_mcap(mcap)
        assert not check.ok and check.damaged_chunks == 1
        assert check.problems[0] == f'the chunk at byte {start} is damaged: it fails its CRC'
        with pytest.raises(BagError, match='fails its CRC.*chase bag-repair'):
            list(read_messages(bag))
        code, out, _ = _main(['bag-repair', str(bag)], capsys)
        assert code == 0 and 'already a valid bag' not in out
        assert f'1 of {len(chunks)} chunks damaged and dropped' in out
        kept = [(m.topic, m.timestamp, m.data) for m in read_messages(bag)]
        lost = msgs[10 * k:10 * (k + 1)]           # a chunk every 10 messages
        assert kept == [(m.topic, m.timestamp, m.data) for m in msgs if m not in lost]
        assert repair_bag(bag).was_valid


def test_a_damaged_chunk_length_loses_only_that_chunk(tmp_path):
    src = tmp_path / 'src'
    msgs = _chunked_copy(SMALL, src)
    data = (src / 'src.mcap').read_bytes()
    second = [s for op, s, _ in _records(data) if op == 0x06][1]
    bag = tmp_path / 'len'
    shutil.copytree(src, bag)
    _flip(bag / 'src.mcap', second + 4, 6)        # the record length: nothing after it fits
    report = repair_bag(bag, tmp_path / 'out')
    assert report.messages == len(msgs) - 10
    assert [m.timestamp for m in read_messages(tmp_path / 'out')] == \
        [m.timestamp for m in msgs[:10] + msgs[20:]]


def test_the_data_section_and_summary_crcs_are_checked(tmp_path):
    bag = crc_copy(SMALL, tmp_path / 'crc')     # the mcap library's writer: every CRC
    mcap = next(bag.glob('*.mcap'))
    assert check_mcap(mcap).ok
    data = mcap.read_bytes()
    records = _records(data)
    header = next(s for op, s, _ in records if op == 0x01)
    stats = next(s for op, s, _ in records if op == 0x0B)
    copy = tmp_path / 'header'
    shutil.copytree(bag, copy)
    _flip(next(copy.glob('*.mcap')), header + 9 + 12 + 3)   # a letter of the library name
    assert check_mcap(next(copy.glob('*.mcap'))).problems == (
        'the data section fails its CRC',)
    copy = tmp_path / 'stats'
    shutil.copytree(bag, copy)
    _flip(next(copy.glob('*.mcap')), stats + 9 + 14)   # the statistics' attachment count
    assert check_mcap(next(copy.glob('*.mcap'))).problems == ('the summary fails its CRC',)


def test_the_committed_samples_pass_the_checks():
    for bag in (SMALL, PENDULUM):
        check = check_mcap(next(bag.glob('*.mcap')))
        assert check.ok and check.chunks >= 3, check
        assert sum(1 for _ in read_messages(bag)) == (50 if bag == SMALL else 193)
