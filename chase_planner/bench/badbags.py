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
Damaged bags, seeded: a fuzzer for every command and library call that reads a bag.

:func:`damaged_variants` copies a good bag and damages the copies: truncated ``.mcap`` files
(to 0 bytes, to the 8-byte magic, at chunk boundaries, anywhere), flipped bits and overwritten
bytes (in chunk data, chunk headers, message indexes, the header, the summary, the footer),
a ``metadata.yaml`` of random bytes, of invalid YAML, of valid YAML of the wrong shape, or
missing, an MCAP of non-ROS JSON messages, an unknown ROS message type, messages of values no
planner publishes (NaN, infinities, 1e300), and paths that are no bag at all (an empty
directory, a file). Variant ``i`` of a seed is the same on every machine.

:func:`run_entry_points` hands one variant to ``chase replay``, ``chase plot``,
``chase bag-repair`` (with an output and in place) and to ``load_run``, ``read_messages`` and
``repair_bag``, and :func:`contract_violation` says whether an outcome breaks the contract: no
traceback; exit 0 (it worked), or exit 2 with one line saying what is wrong with the bag (or,
for ``chase replay``, exit 1 with its JSON line: replayed, not reproduced). A repaired bag must
read. :func:`fuzz_bags` does it all and counts.
"""

import contextlib
import dataclasses
import io
import json
import logging
from pathlib import Path
import random
import shutil
import struct
import subprocess
import sys
import traceback
from typing import Callable, Dict, Iterator, List, Optional, Sequence, Tuple, Union

from chase_planner.errors import UsageError

__all__ = ['BYTE_KINDS', 'ENTRY_POINTS', 'EntryResult', 'FuzzReport', 'KINDS', 'READERS',
           'Variant', 'contract_violation', 'crc_copy', 'damaged_variants', 'fuzz_bags',
           'run_entry_points']

MAGIC = b'\x89MCAP0\r\n'

#: the entry points :func:`run_entry_points` tries, in this order
ENTRY_POINTS = ('chase replay', 'chase plot', 'chase bag-repair -o', 'chase bag-repair',
                'load_run', 'read_messages', 'repair_bag')

#: ``make(src bag, new path, rng, how many of this kind came before) -> detail`` or
#: ``(detail, bytes of the file changed)``
Maker = Callable[[Path, Path, random.Random, int], Union[str, Tuple[str, bool]]]

#: ``main(argv) -> exit code``, e.g. :func:`chase_planner.cli.main` (None: run ``chase`` in a
#: subprocess)
Main = Optional[Callable[[List[str]], int]]


@dataclasses.dataclass(frozen=True)
class Variant:
    """
    One damaged copy of a bag.

    :param name: e.g. ``0007-flip-chunk-data``, unique in a run
    :param kind: the kind of damage (one of :data:`KINDS`)
    :param path: what to hand to the entry points: a bag directory, or a file
    :param detail: what exactly was done (offsets, bits)
    :param detectable: the damage changed bytes that a check of the file must notice: the file
        is truncated, or bytes of a source that carries every CRC MCAP has (see
        :func:`crc_copy`) changed; no reader may take it for a good bag
    """

    name: str
    kind: str
    path: Path
    detail: str
    detectable: bool = False


# -- where the records of the source MCAP are ----------------------------------------------------

def _records(data: bytes) -> List[Tuple[int, int, int]]:
    """Return (opcode, start, end) of each top-level record of an intact MCAP file."""
    out = []
    pos = len(MAGIC)
    while pos + 9 <= len(data) - len(MAGIC):
        op = data[pos]
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        out.append((op, pos, pos + 9 + length))
        if op == 0x02:
            break
        pos += 9 + length
    return out


def _regions(data: bytes) -> Dict[str, List[Tuple[int, int]]]:
    """Return byte ranges [start, end) by what they hold, for aimed damage."""
    recs = _records(data)
    regions: Dict[str, List[Tuple[int, int]]] = {
        'chunk-data': [], 'chunk-header': [], 'message-index': [], 'header': [],
        'summary': [], 'footer': [], 'record-length': []}
    summary_start = None
    for op, start, end in recs:
        regions['record-length'].append((start, start + 9))
        if op == 0x06:
            (clen,) = struct.unpack_from('<I', data, start + 9 + 28)
            payload = start + 9 + 40 + clen
            regions['chunk-header'].append((start, payload))
            regions['chunk-data'].append((payload, end))
        elif op == 0x07:
            regions['message-index'].append((start, end))
        elif op == 0x01:
            regions['header'].append((start, end))
        elif op == 0x02:
            regions['footer'].append((start, len(data)))
            (summary_start,) = struct.unpack_from('<Q', data, start + 9)
    if summary_start:
        footer = regions['footer'][0][0]
        regions['summary'].append((summary_start, footer))
    return {k: v for k, v in regions.items() if v}


def _pick(rng: random.Random, ranges: Sequence[Tuple[int, int]]) -> int:
    start, end = rng.choice(list(ranges))
    return rng.randrange(start, end)


# -- the kinds of damage -------------------------------------------------------------------------

def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return next(dst.glob('*.mcap'))


def _truncate(src: Path, dst: Path, rng: random.Random, nth: int) -> Tuple[str, bool]:
    mcap = _copy(src, dst)
    data = mcap.read_bytes()
    ends = [end for op, _, end in _records(data) if op == 0x06]
    fixed = [0, len(MAGIC), len(MAGIC) + 1, len(data) - 1, len(data) - 37]
    choices = fixed + [rng.choice(ends), rng.choice(ends) - 1, rng.randrange(9, len(data))]
    at = fixed[nth] if nth < len(fixed) else rng.choice(choices)
    mcap.write_bytes(data[:at])
    return f'truncated to {at} of {len(data)} bytes', True


def _flipper(region: Optional[str]) -> Maker:
    def flip(src: Path, dst: Path, rng: random.Random, nth: int) -> Tuple[str, bool]:
        mcap = _copy(src, dst)
        data = bytearray(mcap.read_bytes())
        regions = _regions(bytes(data))
        ranges = regions.get(region, [(0, len(data))]) if region else [(0, len(data))]
        flips = [(_pick(rng, ranges), rng.randrange(8))
                 for _ in range(1 if region else rng.randint(1, 4))]
        before = bytes(data)
        for at, bit in flips:
            data[at] ^= 1 << bit
        mcap.write_bytes(bytes(data))
        return 'bit flips at ' + ', '.join(f'{at}.{bit}' for at, bit in flips), \
            bytes(data) != before
    return flip


def _overwrite(src: Path, dst: Path, rng: random.Random, nth: int) -> Tuple[str, bool]:
    mcap = _copy(src, dst)
    data = bytearray(mcap.read_bytes())
    n = rng.choice([1, 4, 16, 512])
    at = rng.randrange(0, max(1, len(data) - n))
    fill = bytes(n) if rng.random() < 0.3 else rng.randbytes(n)
    changed = bytes(data[at:at + n]) != fill
    data[at:at + n] = fill
    mcap.write_bytes(bytes(data))
    return f'{n} bytes overwritten at {at}', changed


def _metadata_random(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    _copy(src, dst)
    (dst / 'metadata.yaml').write_bytes(rng.randbytes(rng.choice([1, 64, 4096])))
    return 'metadata.yaml of random bytes'


_INVALID_YAML = ('rosbag2_bagfile_information: [\n', 'a: b: c\n', '{{{{', '- a\nb: c\n',
                 'key: "unterminated\n', '\t- tab\n', '%YAML 9.9\n---\na: 1\n',
                 'a: &x 1\nb: *y\n', 'a: 1\na: 2\n', '[' * 3000 + ']' * 3000,
                 '!!python/object:os.system ls\n', 'a: !!binary "%%%"\n')


def _metadata_invalid(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    _copy(src, dst)
    text = _INVALID_YAML[nth % len(_INVALID_YAML)]
    (dst / 'metadata.yaml').write_text(text)
    return f'metadata.yaml of invalid YAML {text!r}'


def _shapes(meta: dict, mcap_name: str) -> List[Tuple[str, object]]:
    """Return (what, document) pairs: valid YAML of the wrong shape, from the real metadata."""
    import copy

    def edit(fn: Callable[[dict], None]) -> dict:
        doc = copy.deepcopy(meta)
        fn(doc['rosbag2_bagfile_information'])
        return doc

    def topic(i: int, key: str, value: object) -> Callable[[dict], None]:
        def fn(info: dict) -> None:
            info['topics_with_message_count'][i]['topic_metadata'][key] = value
        return fn

    def setter(key: str, value: object) -> Callable[[dict], None]:
        def fn(info: dict) -> None:
            info[key] = value
        return fn

    def dropper(key: str) -> Callable[[dict], None]:
        def fn(info: dict) -> None:
            info.pop(key, None)
        return fn

    cmd = next(i for i, t in enumerate(meta['rosbag2_bagfile_information'][
        'topics_with_message_count']) if t['topic_metadata']['name'].endswith('cmd_pose'))
    return [
        ('a list', [1, 2, 3]), ('a number', 42), ('a string', 'rosbag2'), ('empty', None),
        ('an empty mapping', {}), ('the info a number', {'rosbag2_bagfile_information': 5}),
        ('version a string', edit(setter('version', 'nine'))),
        ('version 99', edit(setter('version', 99))),
        ('no version', edit(dropper('version'))),
        ('files a number', edit(setter('files', 3))),
        ('relative_file_paths a number', edit(setter('relative_file_paths', 7))),
        ('another file', edit(setter('relative_file_paths', ['other.mcap']))),
        ('storage sqlite3', edit(setter('storage_identifier', 'sqlite3'))),
        ('storage unknown', edit(setter('storage_identifier', 'tape'))),
        ('topics a number', edit(setter('topics_with_message_count', 5))),
        ('topics a list of numbers', edit(setter('topics_with_message_count', [1, 2]))),
        ('duration a string', edit(setter('duration', 'long'))),
        ('message_count a string', edit(setter('message_count', 'many'))),
        ('compression zstd per file', edit(lambda i: i.update(compression_mode='file',
                                                              compression_format='zstd'))),
        ('compression zstd per message', edit(lambda i: i.update(compression_mode='message',
                                                                 compression_format='zstd'))),
        ('compression lz4', edit(lambda i: i.update(compression_mode='file',
                                                    compression_format='lz4'))),
        ('cmd_pose of an unknown type', edit(topic(cmd, 'type', 'foo_msgs/msg/Bar'))),
        ('cmd_pose a String', edit(topic(cmd, 'type', 'std_msgs/msg/String'))),
        ('cmd_pose renamed', edit(topic(cmd, 'name', '/elsewhere'))),
        ('cmd_pose serialized as json', edit(topic(cmd, 'serialization_format', 'json'))),
        ('cmd_pose QoS garbage', edit(topic(cmd, 'offered_qos_profiles', 'garbage'))),
        ('cmd_pose QoS a list of numbers', edit(topic(cmd, 'offered_qos_profiles', [1, 2]))),
        ('cmd_pose QoS nested deeply', edit(topic(cmd, 'offered_qos_profiles',
                                                  '[' * 1000 + ']' * 1000))),
        ('cmd_pose name a number', edit(topic(cmd, 'name', 12))),
        ('starting_time a list', edit(setter('starting_time', [1]))),
        ('custom_data a list', edit(setter('custom_data', [1]))),
        ('the mcap listed twice', edit(setter('relative_file_paths', [mcap_name, mcap_name]))),
    ]


def _metadata_shape(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    from ruamel.yaml import YAML

    mcap = _copy(src, dst)
    yaml = YAML(typ='safe')
    meta = yaml.load((src / 'metadata.yaml').read_text())
    shapes = _shapes(meta, mcap.name)
    what, doc = shapes[nth % len(shapes)]
    text = io.StringIO()
    yaml.dump(doc, text)
    (dst / 'metadata.yaml').write_text(text.getvalue())
    return f'metadata.yaml of the wrong shape: {what}'


def _metadata_deleted(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    _copy(src, dst)
    if nth % 2:
        (dst / 'metadata.yaml').write_bytes(b'')
        return 'metadata.yaml empty'
    (dst / 'metadata.yaml').unlink()
    return 'metadata.yaml deleted'


def _json_mcap(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    from mcap.writer import CompressionType, Writer

    mcap = _copy(src, dst)
    profile = ('', 'json')[nth % 2]
    with mcap.open('wb') as f:
        w = Writer(f, compression=rng.choice([CompressionType.NONE, CompressionType.ZSTD]))
        w.start(profile=profile)
        schema = w.register_schema('Pose', 'jsonschema', b'{"type": "object"}')
        chans = [w.register_channel(t, 'json', schema) for t in
                 ('/chaser/cmd_pose', '/target/pose', '/chase/status')]
        for k in range(30):
            w.add_message(chans[k % 3], 1000 + k, json.dumps({'x': k, 'y': -k}).encode(),
                          1000 + k)
        w.finish()
    if nth % 4 >= 2:
        (dst / 'metadata.yaml').unlink()
        return f'an MCAP of JSON messages, profile {profile!r}, no metadata.yaml'
    return f'an MCAP of JSON messages, profile {profile!r}, the original metadata.yaml'


def _unknown_type(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    from chase_planner.io.bag import bag_topics, BagWriter, read_messages

    conns = bag_topics(src)
    w = BagWriter(dst)
    mode = nth % 3
    odd = '/chaser/cmd_pose' if mode else '/extra'
    msgtype = 'foo_msgs/msg/Bar' if mode != 2 else 'std_msgs/msg/String'
    out = {}
    for t, c in conns.items():
        if t == odd and mode == 1:
            out[t] = w.add_topic(t, msgtype, c.ext.offered_qos_profiles, msgdef='int32 x',
                                 rihs01='RIHS01_' + '0' * 64)
        elif t == odd and mode == 2:
            out[t] = w.add_topic(t, msgtype, c.ext.offered_qos_profiles)
        else:
            out[t] = w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles)
    if mode == 0:
        out[odd] = w.add_topic(odd, msgtype, msgdef='int32 x', rihs01='RIHS01_' + '0' * 64)
        w.write(out[odd], 1, b'\x00\x01\x00\x00\x05\x00\x00\x00')
    for m in read_messages(src):
        w.write(out[m.topic], m.timestamp, m.data)
    w.close()
    return {0: 'an extra topic of an unknown type', 1: 'chaser/cmd_pose of an unknown type',
            2: 'chaser/cmd_pose recorded as std_msgs/msg/String'}[mode]


_BAD_VALUES = (float('nan'), float('inf'), float('-inf'), 1e300, -1e12, 0.0)
_BAD_FLOAT32 = (float('nan'), float('inf'), float('-inf'), 3e38, -1e12, 0.0)


def _bad_values(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    """Rewrite a few messages of one chase topic with values no planner publishes."""
    from chase_planner.io.bag import bag_topics, BagWriter, read_messages, typestore

    topic = ('/chaser/cmd_pose', '/target/pose', '/obstacles', '/chaser/path')[nth % 4]
    conns = bag_topics(src)
    w = BagWriter(dst)
    out = {t: w.add_topic(t, c.msgtype, c.ext.offered_qos_profiles) for t, c in conns.items()}
    msgs = list(read_messages(src))
    mine = [i for i, m in enumerate(msgs) if m.topic == topic]
    hit = set(rng.sample(mine, min(len(mine), rng.randint(1, 3))))
    done = []
    for i, m in enumerate(msgs):
        data = m.data
        if i in hit:
            msg = m.decode()
            if topic == '/obstacles':
                points = msg.polygon.polygon.points
                if points:
                    setattr(rng.choice(points), rng.choice('xy'), rng.choice(_BAD_FLOAT32))
            elif topic == '/chaser/path':
                if msg.poses:
                    setattr(rng.choice(msg.poses).pose.position, rng.choice('xy'),
                            rng.choice(_BAD_VALUES))
            else:
                setattr(msg.pose.position, rng.choice('xy'), rng.choice(_BAD_VALUES))
            if rng.random() < 0.3:
                msg.header.stamp.sec = rng.choice([0, -1, 2 ** 31 - 1])
            data = bytes(typestore().serialize_cdr(msg, m.msgtype))
            done.append(i)
        w.write(out[m.topic], m.timestamp, data)
    w.close()
    return f'{topic}: messages {done} with values no planner publishes'


def _layout(src: Path, dst: Path, rng: random.Random, nth: int) -> str:
    mode = nth % 7
    if mode == 0:
        dst.mkdir()
        return 'an empty directory'
    if mode == 1:
        dst.write_bytes(rng.randbytes(100))
        return 'a file of random bytes instead of a directory'
    if mode == 2:
        dst.write_text('{"not": "a trace"}\n')
        return 'a JSON file instead of a directory'
    mcap = _copy(src, dst)
    if mode == 3:
        mcap.unlink()
        return 'metadata.yaml and no .mcap file'
    if mode == 4:
        shutil.copy(mcap, dst / 'second.mcap')
        return 'two .mcap files'
    if mode == 5:
        mcap.unlink()
        mcap.mkdir()
        return 'a directory named like the .mcap file'
    (dst / 'metadata.yaml').unlink()
    mcap.rename(dst / 'renamed.mcap')
    return 'the .mcap file renamed, no metadata.yaml'


#: kind of damage -> how to make one variant of it
_MAKERS: Dict[str, Maker] = {
    'truncate': _truncate,
    'flip-chunk-data': _flipper('chunk-data'),
    'flip-chunk-header': _flipper('chunk-header'),
    'flip-message-index': _flipper('message-index'),
    'flip-record-length': _flipper('record-length'),
    'flip-header': _flipper('header'),
    'flip-summary': _flipper('summary'),
    'flip-footer': _flipper('footer'),
    'flip-anywhere': _flipper(None),
    'overwrite-bytes': _overwrite,
    'metadata-random-bytes': _metadata_random,
    'metadata-invalid-yaml': _metadata_invalid,
    'metadata-wrong-shape': _metadata_shape,
    'metadata-missing': _metadata_deleted,
    'json-mcap': _json_mcap,
    'unknown-type': _unknown_type,
    'bad-values': _bad_values,
    'not-a-bag': _layout,
}
#: the kinds of damage, in the order :func:`damaged_variants` cycles through them
KINDS = tuple(_MAKERS)
#: the kinds that damage the bytes of the ``.mcap`` file (detectable in a :func:`crc_copy`)
BYTE_KINDS = tuple(k for k in KINDS if k == 'truncate' or k.startswith(('flip-', 'overwrite-')))


def crc_copy(src: 'Path | str', dst: 'Path | str', chunk_size: int = 8192) -> Path:
    """
    Copy a bag with the ``mcap`` library's writer: chunk, data section and summary CRCs.

    rosbag2's own MCAP writer (``ros2 bag record``) writes chunk and summary CRCs; rosbags'
    writer writes none, so the committed samples carry none. The copy has the same schemas,
    channels (with their metadata), messages and ``metadata.yaml``, in more, smaller chunks.

    :param src: a good bag directory
    :param dst: the new bag directory (must not exist)
    :param chunk_size: bytes per chunk
    :return: ``dst``
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    from mcap.writer import CompressionType, Writer

    src, dst = Path(src), Path(dst)
    mcap = next(src.glob('*.mcap'))
    dst.mkdir()
    shutil.copy(src / 'metadata.yaml', dst / 'metadata.yaml')
    schemas: Dict[int, int] = {}
    channels: Dict[int, int] = {}
    with mcap.open('rb') as f_in, (dst / mcap.name).open('wb') as f_out:
        w = Writer(f_out, chunk_size=chunk_size, compression=CompressionType.NONE,
                   enable_crcs=True, enable_data_crcs=True)
        w.start(profile='ros2', library='chase_planner.bench.badbags')
        for rec in StreamReader(f_in).records:
            if isinstance(rec, Schema) and rec.id not in schemas:
                schemas[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
            elif isinstance(rec, Channel) and rec.id not in channels:
                channels[rec.id] = w.register_channel(rec.topic, rec.message_encoding,
                                                      schemas[rec.schema_id], rec.metadata)
            elif isinstance(rec, Message):
                w.add_message(channels[rec.channel_id], rec.log_time, rec.data,
                              rec.publish_time, rec.sequence)
        w.finish()
    return dst


def damaged_variants(src: 'Path | str', out_dir: 'Path | str', count: int, seed: int = 0,
                     kinds: Sequence[str] = KINDS, crcs: bool = False) -> Iterator[Variant]:
    """
    Yield ``count`` damaged copies of the bag ``src``, written under ``out_dir``.

    The kinds of damage take turns, so any ``count >= len(kinds)`` has each kind; variant ``i``
    depends only on (``seed``, ``i``, ``kinds``, ``crcs``) and ``src``. ``src`` is only read.

    :param src: a good bag directory (e.g. a committed sample bag)
    :param out_dir: an existing directory to write the variants into (one entry each)
    :param count: how many variants
    :param seed: the seed
    :param kinds: the kinds of damage to cycle through (default all, :data:`KINDS`)
    :param crcs: damage a :func:`crc_copy` of ``src`` (written to ``out_dir/crc-source``)
        rather than ``src`` itself, so that every changed byte is :attr:`Variant.detectable`
    """
    src, out_dir = Path(src), Path(out_dir)
    if crcs:
        src = crc_copy(src, out_dir / 'crc-source')
    seen: Dict[str, int] = {}
    for i in range(count):
        kind = kinds[i % len(kinds)]
        nth = seen.get(kind, 0)
        seen[kind] = nth + 1
        rng = random.Random(f'{seed}:{i}:{kind}')
        name = f'{i:04d}-{kind}'
        path = out_dir / name
        made = _MAKERS[kind](src, path, rng, nth)
        detail, changed = made if isinstance(made, tuple) else (made, False)
        yield Variant(name, kind, path, detail, changed and (crcs or kind == 'truncate'))


# -- running the entry points --------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class EntryResult:
    """
    What one entry point did with one variant.

    :param entry: one of :data:`ENTRY_POINTS`
    :param code: the exit code; for a library call 0 (it worked), 2 (it raised a UsageError,
        e.g. a BagError) or 1 (any other exception)
    :param stdout: what it printed (the UsageError's message for a library call)
    :param stderr: what it printed on stderr
    :param traceback: the traceback if an exception escaped
    :param after: what is wrong with the repaired bag, if the entry repaired one
    """

    entry: str
    code: int
    stdout: str
    stderr: str
    traceback: Optional[str] = None
    after: Optional[str] = None


def _cli(main: Main, argv: List[str]) -> Tuple[int, str, str, Optional[str]]:
    if main is None:
        p = subprocess.run([sys.executable, '-m', 'chase_planner.cli', *argv],
                           capture_output=True, text=True, timeout=600)
        tb = p.stderr if 'Traceback (most recent call last)' in p.stderr else None
        return p.returncode, p.stdout, p.stderr, tb
    out, err = io.StringIO(), io.StringIO()
    # what ``chase`` logs goes to stderr, as in a process of its own
    handler = logging.StreamHandler(err)
    handler.setLevel(logging.WARNING)
    handler.setFormatter(logging.Formatter('%(levelname)s %(name)s: %(message)s'))
    logging.getLogger().addHandler(handler)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    except Exception:  # the harness records what a process would print as a traceback
        return 1, out.getvalue(), err.getvalue(), traceback.format_exc()
    finally:
        logging.getLogger().removeHandler(handler)
    return code, out.getvalue(), err.getvalue(), None


def _library(call: Callable[[], str]) -> Tuple[int, str, str, Optional[str]]:
    try:
        said = call()
    except UsageError as exc:
        return 2, str(exc), '', None
    except Exception:  # the harness records the traceback: a bug, not a verdict on the bag
        return 1, '', '', traceback.format_exc()
    return 0, said, '', None


def _check_repaired(bag: Path) -> Optional[str]:
    """Return what is wrong with a bag that a repair wrote, or None (it reads and checks)."""
    from chase_planner.io.bag import read_messages

    try:
        for _ in read_messages(bag):   # reading checks what a repair would (open_reader)
            pass
    except UsageError as exc:
        return f'the repaired bag does not read: {exc}'
    except Exception:  # the harness records the traceback
        return 'the repaired bag does not read: traceback: ' + \
            traceback.format_exc().strip().splitlines()[-1]
    return None


def run_entry_points(variant: Variant, scratch: 'Path | str', main: Main = None,
                     entries: Sequence[str] = ENTRY_POINTS) -> List[EntryResult]:
    """
    Run each entry point on one variant; every in-place repair works on its own copy.

    :param variant: the damaged bag
    :param scratch: an empty directory for outputs and copies
    :param main: ``chase``'s main function to call in this process (e.g.
        :func:`chase_planner.cli.main`), or None to run ``python -m chase_planner.cli``
    :param entries: the entry points to run (default all, :data:`ENTRY_POINTS`)
    """
    from chase_planner.io.bag import read_messages, repair_bag
    from chase_planner.io.run import load_run

    scratch = Path(scratch)
    bag = variant.path

    def copy(name: str) -> Path:
        dst = scratch / name / bag.name
        dst.parent.mkdir(parents=True)
        if bag.is_dir():
            shutil.copytree(bag, dst)
        elif bag.exists():
            shutil.copy(bag, dst)
        return dst

    results = []
    for entry in entries:
        after = None
        if entry == 'chase replay':
            res = _cli(main, ['replay', str(bag)])
        elif entry == 'chase plot':
            res = _cli(main, ['plot', str(bag), '-o', str(scratch / 'plot.png'),
                              '--size', '200x150'])
        elif entry == 'chase bag-repair -o':
            out = scratch / 'repaired-cli'
            res = _cli(main, ['bag-repair', str(bag), '-o', str(out)])
            after = _check_repaired(out) if res[0] == 0 else None
        elif entry == 'chase bag-repair':
            target = copy('in-place-cli')
            res = _cli(main, ['bag-repair', str(target)])
            after = _check_repaired(target if target.is_dir() else target.parent) \
                if res[0] == 0 else None
        elif entry == 'load_run':
            res = _library(lambda: f'{len(load_run(bag).cmd)} commands')
        elif entry == 'read_messages':
            res = _library(lambda: f'{sum(1 for m in read_messages(bag))} messages')
        elif entry == 'repair_bag':
            out = scratch / 'repaired-lib'
            res = _library(lambda: 'already a valid bag' if repair_bag(bag, out).was_valid
                           else 'repaired')
            after = _check_repaired(out) if res[0] == 0 else None
        else:
            raise ValueError(f'unknown entry point {entry!r}')
        results.append(EntryResult(entry, *res, after=after))
    return results


#: the entry points that read a bag (and must refuse a damaged one)
READERS = ('chase replay', 'chase plot', 'load_run', 'read_messages')


def contract_violation(result: EntryResult, detectable: bool = False) -> Optional[str]:
    """
    Return how an outcome breaks the contract for damaged bags, or None if it keeps it.

    The contract: no traceback; exit 0, or exit 2 with one line (stderr is one ``error: ...``
    line for a command, the exception's message for a library call); ``chase replay`` may exit
    1 with its one JSON line (replayed, not reproduced); a repaired bag reads and is valid.
    Damage that is :attr:`Variant.detectable` is noticed: the readers exit 2, a repair never
    finds the bag valid.

    :param result: the outcome
    :param detectable: the variant's damage is detectable
    """
    if result.traceback is not None:
        return 'traceback: ' + result.traceback.strip().splitlines()[-1]
    if result.after is not None:
        return result.after
    if detectable and result.entry in READERS and result.code in (0, 1):
        return f'exit {result.code}: the damage went unnoticed'
    if detectable and 'already a valid bag' in result.stdout:
        return 'found a damaged bag valid'
    if result.code == 0:
        return None
    if result.code == 1 and result.entry == 'chase replay':
        lines = result.stdout.strip().splitlines()
        try:
            ok = len(lines) == 1 and json.loads(lines[0])['reproduced'] is False
        except (ValueError, KeyError, TypeError):
            ok = False
        return None if ok else f'exit 1 without its JSON line: {result.stdout!r}'
    if result.code != 2:
        return f'exit {result.code}'
    if result.entry.startswith('chase'):
        lines = result.stderr.strip().splitlines()
        if len(lines) != 1 or not lines[0].startswith('error: '):
            return f'exit 2 without one error line on stderr: {result.stderr!r}'
        text = lines[0]
    else:
        text = result.stdout
    if '\n' in text.strip() or not text.strip():
        return f'exit 2 without one line: {text!r}'
    return None


@dataclasses.dataclass(frozen=True)
class FuzzReport:
    """
    What :func:`fuzz_bags` tried and found.

    :param variants: damaged bags tried
    :param runs: entry point runs (variants x entry points)
    :param tracebacks: runs where an exception escaped
    :param violations: (variant name, its detail, entry point, what broke the contract)
    :param codes: exit code -> runs
    """

    variants: int
    runs: int
    tracebacks: int
    violations: Tuple[Tuple[str, str, str, str], ...]
    codes: Dict[int, int]


def fuzz_bags(sources: Sequence['Path | str'], work: 'Path | str', count: int, seed: int = 0,
              main: Main = None, entries: Sequence[str] = ENTRY_POINTS,
              crcs: Sequence[bool] = (False, True), kinds: Sequence[str] = KINDS) -> FuzzReport:
    """
    Damage ``count`` copies of each source bag and run every entry point on each.

    :param sources: good bag directories, only read
    :param work: an existing directory for the variants and the outputs (it fills up; the
        caller removes it)
    :param count: variants per source bag and ``crcs`` value
    :param seed: the seed (source ``j`` uses ``seed + j``)
    :param main: see :func:`run_entry_points`
    :param entries: the entry points to run (default all)
    :param crcs: damage the sources as they are (False), and/or a :func:`crc_copy` (True)
    :param kinds: the kinds of damage (default all, :data:`KINDS`)
    :return: the counts; ``len(sources) * len(crcs) * count`` variants
    """
    work = Path(work)
    variants = runs = tracebacks = 0
    violations = []
    codes: Dict[int, int] = {}
    for j, src in enumerate(sources):
        for crc in crcs:
            bag_dir = work / f'src{j}{"-crc" if crc else ""}'
            bag_dir.mkdir()
            for v in damaged_variants(src, bag_dir, count, seed + j, kinds, crc):
                variants += 1
                scratch = work / f'out-{bag_dir.name}-{v.name}'
                scratch.mkdir()
                for r in run_entry_points(v, scratch, main, entries):
                    runs += 1
                    codes[r.code] = codes.get(r.code, 0) + 1
                    tracebacks += r.traceback is not None
                    why = contract_violation(r, v.detectable)
                    if why is not None:
                        violations.append((f'{bag_dir.name}/{v.name}', v.detail, r.entry, why))
                shutil.rmtree(scratch)
    return FuzzReport(variants, runs, tracebacks, tuple(violations), dict(sorted(codes.items())))
