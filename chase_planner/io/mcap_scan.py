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
An MCAP file, record by record: what is damaged in it, and what survived.

:func:`scan_mcap` walks every record of the file and never raises on its bytes. It checks the
CRCs the file carries (each chunk's, the data section's, the summary's; 0 means "not
computed", as in files written by rosbags) and, since a file may carry none, the structure:
every record fits, a chunk's sizes agree with its header and its records with its size, every
message's channel is defined, the message indexes point at the messages, the summary's chunk
index, statistics and offsets describe the data section, the schemas and channels of the summary
are those of the data section, the footer ends the file. Each finding is one short sentence in
:attr:`McapScan.problems` (damage: repairable) or :attr:`McapScan.foreign` (not a ROS 2 bag).

After a record that does not fit (a damaged length), the walk resumes at the next chunk whose
structure and CRC check, so a repair keeps every good chunk, the ones after the damage too.

This module knows the MCAP format only (https://mcap.dev/spec), nothing of rosbags or ROS.
"""

import dataclasses
import struct
from typing import Any, Callable, Dict, List, Optional, Tuple
import zlib

__all__ = ['MAGIC', 'McapChannel', 'McapChunk', 'McapMessage', 'McapScan', 'McapSchema',
           'ROS2_SCHEMA_ENCODINGS', 'scan_mcap']

MAGIC = b'\x89MCAP0\r\n'

OP_HEADER = 0x01
OP_FOOTER = 0x02
OP_SCHEMA = 0x03
OP_CHANNEL = 0x04
OP_MESSAGE = 0x05
OP_CHUNK = 0x06
OP_MESSAGE_INDEX = 0x07
OP_CHUNK_INDEX = 0x08
OP_ATTACHMENT = 0x09
OP_ATTACHMENT_INDEX = 0x0A
OP_STATISTICS = 0x0B
OP_METADATA = 0x0C
OP_METADATA_INDEX = 0x0D
OP_SUMMARY_OFFSET = 0x0E
OP_DATA_END = 0x0F

_DATA_OPS = {OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX, OP_ATTACHMENT,
             OP_METADATA}
_SUMMARY_OPS = {OP_SCHEMA, OP_CHANNEL, OP_CHUNK_INDEX, OP_ATTACHMENT_INDEX, OP_STATISTICS,
                OP_METADATA_INDEX, OP_SUMMARY_OFFSET}
#: the footer record and the closing magic
_FOOTER_SIZE = 9 + 20 + len(MAGIC)
#: schema encodings of ROS 2 message definitions
ROS2_SCHEMA_ENCODINGS = ('ros2msg', 'ros2idl')


class _Bad(Exception):
    """Bytes that do not parse as the record they should be (internal to the scan)."""


class _Fields:
    """Little-endian fields of one record body; running past its end raises :class:`_Bad`."""

    def __init__(self, data: bytes, start: int, end: int) -> None:
        self.data, self.pos, self.end = data, start, end

    def _take(self, n: int) -> int:
        at = self.pos
        if n < 0 or at + n > self.end:
            raise _Bad('a field runs past the end of its record')
        self.pos = at + n
        return at

    def u8(self) -> int:
        return self.data[self._take(1)]

    def u16(self) -> int:
        return struct.unpack_from('<H', self.data, self._take(2))[0]

    def u32(self) -> int:
        return struct.unpack_from('<I', self.data, self._take(4))[0]

    def u64(self) -> int:
        return struct.unpack_from('<Q', self.data, self._take(8))[0]

    def raw(self, n: int) -> bytes:
        at = self._take(n)
        return bytes(self.data[at:at + n])

    def text(self) -> str:
        try:
            return self.raw(self.u32()).decode('utf-8')
        except UnicodeDecodeError:
            raise _Bad('a string is not UTF-8') from None

    def _map(self, key: Callable[['_Fields'], Any], value: Callable[['_Fields'], Any]
             ) -> Dict[Any, Any]:
        n = self.u32()
        end = self.pos + n
        if end > self.end:
            raise _Bad('a map runs past the end of its record')
        out = {}
        while self.pos < end:
            k = key(self)
            out[k] = value(self)
        if self.pos != end:
            raise _Bad('a map does not end where its length says')
        return out

    def text_map(self) -> Dict[str, str]:
        return self._map(_Fields.text, _Fields.text)

    def int_map(self, key: Callable[['_Fields'], int]) -> Dict[int, int]:
        return self._map(key, _Fields.u64)


@dataclasses.dataclass(frozen=True)
class McapSchema:
    """A schema record: ``name`` is the ROS type, ``data`` its definition."""

    schema_id: int
    name: str
    encoding: str
    data: bytes


@dataclasses.dataclass(frozen=True)
class McapChannel:
    """A channel record: a topic, its message encoding and metadata (rosbag2: QoS, hash)."""

    channel_id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: Dict[str, str]


@dataclasses.dataclass(frozen=True)
class McapMessage:
    """A message record: ``offset`` is where it starts in its chunk's records (or the file)."""

    channel_id: int
    log_time: int
    offset: int
    data: bytes


@dataclasses.dataclass
class McapChunk:
    """
    A chunk record found in the file, good or damaged.

    :param offset: where the record starts in the file
    :param end: where it ends
    :param damage: why it is unusable (None: good)
    :param crc: the CRC it carries (0: none)
    """

    offset: int
    end: int
    start_time: int = 0
    end_time: int = 0
    compression: str = ''
    compressed_size: int = 0
    uncompressed_size: int = 0
    crc: int = 0
    damage: Optional[str] = None
    messages: List[McapMessage] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class McapScan:
    """
    What :func:`scan_mcap` found in an MCAP file.

    :param size: the file's size, bytes
    :param problems: the damage found, one sentence each, the first found first
    :param foreign: why the file is not a ROS 2 bag, if it is not
    :param profile: the header's profile (None: no readable header)
    :param chunks: every chunk record found (see :attr:`McapChunk.damage`)
    :param messages: messages outside chunks (unchunked files)
    :param schemas: schema id -> schema (data section, then summary)
    :param channels: channel id -> channel (data section, then summary)
    :param unusable: bytes of the file that no good record covers (a cut tail, skipped bytes)
    :param footer: the footer was found
    """

    size: int
    problems: List[str] = dataclasses.field(default_factory=list)
    foreign: List[str] = dataclasses.field(default_factory=list)
    profile: Optional[str] = None
    chunks: List[McapChunk] = dataclasses.field(default_factory=list)
    messages: List[McapMessage] = dataclasses.field(default_factory=list)
    schemas: Dict[int, McapSchema] = dataclasses.field(default_factory=dict)
    channels: Dict[int, McapChannel] = dataclasses.field(default_factory=dict)
    unusable: int = 0
    footer: bool = False

    @property
    def ok(self) -> bool:
        """Return True if nothing is damaged and it is a ROS 2 bag."""
        return not self.problems and not self.foreign

    @property
    def damaged_chunks(self) -> int:
        """Return how many chunks are damaged."""
        return sum(1 for c in self.chunks if c.damage is not None)

    def all_messages(self) -> List[McapMessage]:
        """Return the messages of the good chunks and those outside chunks, in file order."""
        out = [m for c in self.chunks if c.damage is None for m in c.messages]
        return out + self.messages

    def channel_counts(self) -> Dict[int, int]:
        """Return channel id -> messages in the good chunks and outside chunks."""
        counts: Dict[int, int] = {}
        for m in self.all_messages():
            counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
        return counts


def _schema(f: _Fields) -> McapSchema:
    sid = f.u16()
    name, encoding = f.text(), f.text()
    return McapSchema(sid, name, encoding, f.raw(f.u32()))


def _channel(f: _Fields) -> McapChannel:
    cid, schema_id = f.u16(), f.u16()
    topic, encoding = f.text(), f.text()
    return McapChannel(cid, schema_id, topic, encoding, f.text_map())


def _message(f: _Fields, offset: int) -> McapMessage:
    cid = f.u16()
    f.u32()  # sequence
    log_time = f.u64()
    f.u64()  # publish time
    return McapMessage(cid, log_time, offset, f.raw(f.end - f.pos))


def _decompress(compression: str, payload: bytes, size: int) -> bytes:
    if compression == '':
        return payload
    if compression == 'zstd':
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        try:
            return zstd.decompress(payload)
        except zstd.ZstdError as exc:
            raise _Bad(f'its zstd data does not decompress ({exc})') from None
    if compression == 'lz4':
        import lz4.frame
        try:
            return lz4.frame.decompress(payload)
        except RuntimeError as exc:
            raise _Bad(f'its lz4 data does not decompress ({exc})') from None
    raise _Bad(f'unknown compression {compression!r}')


class _Scanner:
    """One walk over the bytes of an MCAP file, filling an :class:`McapScan`."""

    def __init__(self, data: bytes) -> None:
        self.data = data
        self.scan = McapScan(len(data))
        self.data_defs: Dict[Tuple[int, int], object] = {}   # (op, id) -> data-section record
        self.summary_defs: Dict[Tuple[int, int], object] = {}
        self.chunk_at: Dict[int, McapChunk] = {}
        self.record_at: Dict[int, Tuple[int, int]] = {}      # offset -> (op, end)
        self.metadata_at: Dict[int, int] = {}                # offset -> end
        self.attachment_at: Dict[int, int] = {}
        self.last_chunk: Optional[McapChunk] = None
        self.data_end: Optional[int] = None                  # where the summary may start
        self.summary: List[Tuple[int, int, int]] = []       # (op, start, end) after DataEnd
        self.chunk_indexes: List[Tuple[int, dict]] = []
        self.statistics: Optional[dict] = None
        self.offsets: List[Tuple[int, int, int, int]] = []   # (record start, op, start, length)
        self.covered = 0

    def problem(self, text: str) -> None:
        if text not in self.scan.problems:
            self.scan.problems.append(text)

    # -- records ------------------------------------------------------------------------------

    def record(self, pos: int) -> Optional[Tuple[int, int, int]]:
        """Return (opcode, body start, end) of the record at ``pos`` if it fits in the file."""
        if pos + 9 > len(self.data):
            return None
        op = self.data[pos]
        (length,) = struct.unpack_from('<Q', self.data, pos + 1)
        end = pos + 9 + length
        return (op, pos + 9, end) if end <= len(self.data) else None

    def chunk(self, pos: int, body: int, end: int) -> McapChunk:
        """Parse a chunk record; raise :class:`_Bad` if its header is not one."""
        f = _Fields(self.data, body, end)
        c = McapChunk(pos, end, f.u64(), f.u64())
        c.uncompressed_size = f.u64()
        c.crc = f.u32()
        c.compression = f.text()
        c.compressed_size = f.u64()
        if f.pos + c.compressed_size > end:
            raise _Bad('its data runs past the end of the record')
        if c.compression == '' and c.compressed_size != c.uncompressed_size:
            raise _Bad('its sizes disagree')
        payload = f.raw(c.compressed_size)
        try:
            raw = _decompress(c.compression, payload, c.uncompressed_size)
            if len(raw) != c.uncompressed_size:
                raise _Bad(f'it holds {len(raw)} bytes, its header says {c.uncompressed_size}')
            if c.crc and zlib.crc32(raw) != c.crc:
                raise _Bad('it fails its CRC')
            self.chunk_records(c, raw)
        except _Bad as exc:
            c.damage = str(exc)
        return c

    def chunk_records(self, c: McapChunk, raw: bytes) -> None:
        """Parse the records of a chunk (schemas, channels, messages)."""
        pos = 0
        found: Dict[Tuple[int, int], object] = {}
        while pos < len(raw):
            if pos + 9 > len(raw):
                raise _Bad(f'a record at byte {pos} of its data is cut short')
            op = raw[pos]
            (length,) = struct.unpack_from('<Q', raw, pos + 1)
            end = pos + 9 + length
            if end > len(raw):
                raise _Bad(f'a record at byte {pos} of its data runs past its end')
            f = _Fields(raw, pos + 9, end)
            if op == OP_MESSAGE:
                m = _message(f, pos)
                if not c.start_time <= m.log_time <= c.end_time:
                    raise _Bad('a message lies outside its time range')
                c.messages.append(m)
            elif op == OP_SCHEMA:
                s = _schema(f)
                found[(op, s.schema_id)] = s
            elif op == OP_CHANNEL:
                ch = _channel(f)
                found[(op, ch.channel_id)] = ch
            else:
                raise _Bad(f'a record of type 0x{op:02x} is not allowed in a chunk')
            pos = end
        for key, rec in found.items():
            self.define(key, rec, self.data_defs, f'chunk at byte {c.offset}')

    def define(self, key: Tuple[int, int], rec: object, defs: Dict, where: str) -> None:
        what = 'schema' if key[0] == OP_SCHEMA else 'channel'
        old = self.data_defs.get(key, defs.get(key))
        if old is not None and old != rec:
            self.problem(f'{what} {key[1]} of the {where} differs from its first definition')
            return
        defs[key] = rec

    def resync(self, start: int) -> Optional[int]:
        """Return the offset of the next chunk at or after ``start`` that checks, or None."""
        pos = start
        while True:
            pos = self.data.find(bytes([OP_CHUNK]), pos)
            if pos < 0:
                return None
            rec = self.record(pos)
            if rec is not None and rec[2] - rec[1] >= 40:
                try:
                    c = self.chunk(pos, rec[1], rec[2])
                except _Bad:
                    c = None
                if c is not None and c.damage is None and c.messages:
                    return pos
            pos += 1

    def walk(self) -> None:
        data, scan = self.data, self.scan
        if not data:
            self.problem('the file is empty (0 bytes)')
            return
        if not data.startswith(MAGIC):
            if MAGIC.startswith(data):
                self.problem(f'the file is cut to {len(data)} bytes, less than its magic')
            else:
                scan.foreign.append('it is not an MCAP file (no MCAP magic)')
            return
        pos = len(MAGIC)
        first = True
        while True:
            if pos >= len(data):
                self.problem(f'the file ends at byte {len(data)} without its footer (cut off, '
                             'e.g. the recorder was killed)')
                break
            rec = self.record(pos)
            ok = False
            if rec is not None:
                op, body, end = rec
                try:
                    ok = self.one(op, pos, body, end, first)
                except _Bad as exc:
                    self.problem(f'the record at byte {pos} is damaged ({exc})')
                first = False
            else:
                self.problem(f'the record at byte {pos} runs past the end of the file (cut off '
                             'or damaged)')
            if ok is None:        # the footer
                break
            if ok:
                self.covered += end - pos
                pos = end
                continue
            nxt = self.resync(pos + 1)
            if nxt is None:
                break
            pos = nxt
        scan.unusable = len(data) - len(MAGIC) - self.covered

    def one(self, op: int, pos: int, body: int, end: int, first: bool) -> Optional[bool]:
        """Handle one record; return True to go on, None after the footer, False to resync."""
        f = _Fields(self.data, body, end)
        if first:
            if op != OP_HEADER:
                self.problem('the file does not start with a header record')
            else:
                self.scan.profile = f.text()
                f.text()  # library
                if self.scan.profile != 'ros2':
                    self.scan.foreign.append(f'its profile is {self.scan.profile!r}, not ros2')
                return True
        self.record_at[pos] = (op, end)
        in_summary = self.data_end is not None
        if in_summary and op not in _SUMMARY_OPS and op != OP_FOOTER:
            raise _Bad(f'a record of type 0x{op:02x} after the data end')
        if not in_summary and op not in _DATA_OPS and op != OP_DATA_END:
            raise _Bad(f'unknown or misplaced record type 0x{op:02x}')
        if in_summary and op != OP_FOOTER:
            self.summary.append((op, pos, end))
        if op == OP_CHUNK:
            c = self.chunk(pos, body, end)
            self.scan.chunks.append(c)
            self.chunk_at[pos] = c
            self.last_chunk = c
            if c.damage is not None:
                self.problem(f'the chunk at byte {pos} is damaged: {c.damage}')
            return True
        if op == OP_MESSAGE_INDEX:
            self.message_index(f, pos)
            return True
        self.last_chunk = None
        defs = self.summary_defs if in_summary else self.data_defs
        where = 'summary' if in_summary else 'data section'
        if op == OP_SCHEMA:
            s = _schema(f)
            self.define((op, s.schema_id), s, defs, where)
        elif op == OP_CHANNEL:
            ch = _channel(f)
            self.define((op, ch.channel_id), ch, defs, where)
        elif op == OP_MESSAGE:
            self.scan.messages.append(_message(f, pos))
        elif op == OP_METADATA:
            f.text()
            f.text_map()
            self.metadata_at[pos] = end
        elif op == OP_ATTACHMENT:
            self.attachment(f, pos, body)
        elif op == OP_DATA_END:
            crc = f.u32()
            if crc and zlib.crc32(self.data[:pos]) != crc:
                self.problem('the data section fails its CRC')
            self.data_end = end
        elif op == OP_CHUNK_INDEX:
            self.chunk_indexes.append((pos, self.chunk_index(f)))
        elif op == OP_STATISTICS:
            self.statistics = self.statistics_record(f)
        elif op == OP_SUMMARY_OFFSET:
            self.offsets.append((pos, f.u8(), f.u64(), f.u64()))
        elif op == OP_METADATA_INDEX:
            at, length = f.u64(), f.u64()
            if self.metadata_at.get(at) != at + length:
                self.problem(f'the metadata index points at byte {at}, where no metadata is')
        elif op == OP_ATTACHMENT_INDEX:
            at, length = f.u64(), f.u64()
            if self.attachment_at.get(at) != at + length:
                self.problem(f'the attachment index points at byte {at}, where no attachment '
                             'is')
        elif op == OP_FOOTER:
            self.footer(f, pos, end)
            return None
        return True

    def attachment(self, f: _Fields, pos: int, body: int) -> None:
        f.u64()
        f.u64()
        f.text()
        f.text()
        f.raw(f.u64())
        upto = f.pos
        crc = f.u32()
        if crc and zlib.crc32(self.data[body:upto]) != crc:
            self.problem(f'the attachment at byte {pos} fails its CRC')
        self.attachment_at[pos] = f.end

    def message_index(self, f: _Fields, pos: int) -> None:
        cid = f.u16()
        n = f.u32()
        end = f.pos + n
        if end > f.end or (end - f.pos) % 16:
            raise _Bad('its entries do not fit')
        entries = []
        while f.pos < end:
            entries.append((f.u64(), f.u64()))
        c = self.last_chunk
        if c is None or c.damage is not None:
            return
        mine = {(m.log_time, m.offset) for m in c.messages if m.channel_id == cid}
        if set(entries) != mine or len(entries) != len(mine):
            self.problem(f'the message index at byte {pos} does not match its chunk')

    def chunk_index(self, f: _Fields) -> dict:
        return {'start_time': f.u64(), 'end_time': f.u64(), 'offset': f.u64(),
                'length': f.u64(), 'index_offsets': f.int_map(_Fields.u16),
                'index_length': f.u64(), 'compression': f.text(),
                'compressed_size': f.u64(), 'uncompressed_size': f.u64()}

    def statistics_record(self, f: _Fields) -> dict:
        return {'messages': f.u64(), 'schemas': f.u16(), 'channels': f.u32(),
                'attachments': f.u32(), 'metadata': f.u32(), 'chunks': f.u32(),
                'start_time': f.u64(), 'end_time': f.u64(),
                'per_channel': f.int_map(_Fields.u16)}

    def footer(self, f: _Fields, pos: int, end: int) -> None:
        self.scan.footer = True
        summary_start, offsets_start, crc = f.u64(), f.u64(), f.u32()
        if self.data[end:] != MAGIC:
            self.problem('the footer is not followed by the closing magic at the end of the '
                         'file')
        if summary_start:
            if summary_start != self.data_end:
                self.problem(f'the footer says the summary starts at byte {summary_start}, it '
                             f'starts at {self.data_end}')
            elif crc and zlib.crc32(self.data[summary_start:pos + 25]) != crc:
                self.problem('the summary fails its CRC')
        elif self.summary:
            self.problem('the footer has no summary offset, yet a summary follows the data')
        if offsets_start and not any(s == offsets_start and op == OP_SUMMARY_OFFSET
                                     for op, s, _ in self.summary):
            self.problem(f'the footer says the summary offsets start at byte {offsets_start}, '
                         'where none is')
        self.covered += len(self.data) - pos   # the footer and the closing magic

    # -- cross-checks -------------------------------------------------------------------------

    def cross_check(self) -> None:
        scan = self.scan
        for key, rec in self.summary_defs.items():
            self.data_defs.setdefault(key, rec)
        scan.schemas = {k[1]: v for k, v in self.data_defs.items() if k[0] == OP_SCHEMA}
        scan.channels = {k[1]: v for k, v in self.data_defs.items() if k[0] == OP_CHANNEL}
        for ch in scan.channels.values():
            schema = scan.schemas.get(ch.schema_id)
            if ch.message_encoding != 'cdr':
                scan.foreign.append(f'topic {ch.topic} is encoded as {ch.message_encoding!r}, '
                                    'not cdr')
            elif schema is None:
                self.problem(f'topic {ch.topic} has no schema')
            elif schema.encoding not in ROS2_SCHEMA_ENCODINGS:
                scan.foreign.append(f'topic {ch.topic} has a {schema.encoding!r} schema, not a '
                                    'ROS 2 message definition')
        unknown = {m.channel_id for m in scan.all_messages()} - set(scan.channels)
        if unknown:
            self.problem(f'messages on undefined channel(s) {sorted(unknown)}')
        good = all(c.damage is None for c in scan.chunks) and not scan.problems
        if self.chunk_indexes:
            self.check_chunk_indexes()
        if self.statistics is not None and good:
            self.check_statistics()
        self.check_offsets()

    def check_chunk_indexes(self) -> None:
        listed = set()
        for pos, ix in self.chunk_indexes:
            c = self.chunk_at.get(ix['offset'])
            listed.add(ix['offset'])
            if c is None:
                self.problem(f'the chunk index at byte {pos} points at byte {ix["offset"]}, '
                             'where no chunk is')
                continue
            same = (c.end - c.offset == ix['length'] and c.start_time == ix['start_time']
                    and c.end_time == ix['end_time'] and c.compression == ix['compression']
                    and c.compressed_size == ix['compressed_size']
                    and c.uncompressed_size == ix['uncompressed_size'])
            indexes = all(self.record_at.get(at, (None,))[0] == OP_MESSAGE_INDEX
                          for at in ix['index_offsets'].values())
            if not same or not indexes:
                self.problem(f'the chunk index at byte {pos} does not match its chunk')
        missing = [c.offset for c in self.scan.chunks if c.offset not in listed]
        if missing:
            self.problem(f'the chunk at byte {missing[0]} is missing from the summary')

    def check_statistics(self) -> None:
        st = self.statistics
        scan = self.scan
        msgs = scan.all_messages()
        counts = scan.channel_counts()
        listed = {k: v for k, v in st['per_channel'].items() if v}
        times = [m.log_time for m in msgs]
        span = (min(times), max(times)) if times else None
        agree = (st['messages'] == len(msgs) and st['chunks'] == len(scan.chunks)
                 and listed == counts
                 and (span is None or (st['start_time'], st['end_time']) == span))
        if not agree:
            self.problem('the summary statistics do not match the messages')

    def check_offsets(self) -> None:
        starts = {s: (op, e) for op, s, e in self.summary}
        for pos, op, start, length in self.offsets:
            at, end = start, start + length
            while at < end and at in starts and starts[at][0] == op:
                at = starts[at][1]
            if at != end:
                self.problem(f'the summary offset at byte {pos} does not match the summary')


def scan_mcap(data: bytes) -> McapScan:
    """
    Check every record of an MCAP file and collect what is usable.

    :param data: the file's bytes
    :return: the findings; nothing in ``data`` makes this raise
    """
    s = _Scanner(data)
    s.walk()
    if s.scan.profile is not None or s.scan.chunks:
        s.cross_check()
    return s.scan
