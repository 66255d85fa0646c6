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
rosbag2 MCAP bags, the container: writing (crash-tolerant), reading and repairing.

Bags are rosbag2 directories: ``metadata.yaml`` version 9 plus one ``.mcap`` file with profile
ros2, ros2msg schemas, cdr messages and the offered QoS in the channel metadata, as written by
rosbags' :class:`~rosbags.rosbag2.Writer`. This module never imports rclpy, and knows only
topics, types, QoS, log times and CDR bytes: what the messages of a chase mean is
:mod:`chase_planner.io.run`'s business.

Crash tolerance: rosbags keeps the pending chunk in memory (up to 1 MiB) and writes the summary
and ``metadata.yaml`` only on ``close()``. :meth:`BagWriter.flush` closes the pending chunk and
flushes the file, so a process killed without closing loses only what arrived since the last
flush; :func:`repair_bag` turns what survived into a valid bag again.

Damage: a bag is read only after its ``.mcap`` files passed :func:`check_mcap` (every CRC the
file carries, and its structure, :mod:`chase_planner.io.mcap_scan`) and its ``metadata.yaml``
agrees with them. Anything else is a :class:`BagError`: one line naming the file, what is wrong
and what to do. rosbags' reader is then given only files it can read; what it still raises on
bytes it does not expect is caught by name (:data:`READER_ERRORS`), never as ``Exception``.
:class:`BagWriter` writes the chunk CRCs and the summary CRC that rosbags' writer leaves at 0.
"""

import dataclasses
import functools
from io import BytesIO
import logging
import os
from pathlib import Path
import shutil
import struct
from typing import Any, Dict, Iterable, Iterator, List, Optional, Sequence, Tuple
import zlib

from chase_planner.errors import UsageError
from chase_planner.io.mcap_scan import McapScan, scan_mcap
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness
from rosbags.interfaces import QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError, WriterError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import Channel as McapChannel
from rosbags.rosbag2.storage_mcap import McapWriter, write_channel, write_string
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores

try:
    from compression import zstd    # Python >= 3.14, as rosbags imports it
except ImportError:
    from backports import zstd

__all__ = ['BagError', 'BagMessage', 'BagWriter', 'McapCheck', 'READER_ERRORS', 'RepairReport',
           'Salvage', 'bag_topics', 'check_mcap', 'make_qos', 'mcap_files', 'open_reader',
           'read_messages', 'repair_bag', 'salvage_mcap', 'typestore']

logger = logging.getLogger(__name__)

#: what rosbags' reader raises on a bag it cannot read, besides its ReaderError: its MCAP
#: parser calls ord() on an empty read (TypeError), unpacks short buffers (struct.error),
#: decodes strings (UnicodeDecodeError), looks up QoS keys and schema encodings (KeyError),
#: and decompresses zstd (ZstdError). Only these are caught around rosbags' calls.
READER_ERRORS = (ReaderError, struct.error, UnicodeDecodeError, KeyError, ValueError, TypeError,
                 zstd.ZstdError)
#: what to do about a damaged bag
_REPAIR = 'run: chase bag-repair {}'

_TYPESTORE = None


def typestore() -> Any:
    """Get the ROS 2 Jazzy typestore, created once."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


class BagError(UsageError):
    """A bag that cannot be written, read or repaired; the message (one line) says why."""


def _one_line(text: object, limit: int = 200) -> str:
    """Return a library's message on one line, at most ``limit`` characters."""
    line = ' '.join(str(text).split())
    return line if len(line) <= limit else line[:limit - 3] + '...'


@dataclasses.dataclass(frozen=True)
class BagMessage:
    """
    One recorded message.

    :param topic: fully qualified topic name
    :param msgtype: ROS type name, e.g. ``geometry_msgs/msg/PoseStamped``
    :param timestamp: log time in nanoseconds
    :param data: the CDR bytes as received
    """

    topic: str
    msgtype: str
    timestamp: int
    data: bytes

    def decode(self) -> Any:
        """
        Deserialize the CDR bytes with the Jazzy typestore.

        :raises BagError: the type is not a Jazzy message type, or the bytes do not decode
        """
        store = typestore()
        if self.msgtype not in store.fielddefs:
            raise BagError(f'{self.topic}: type {self.msgtype} is not a ROS 2 Jazzy message '
                           'type; cannot decode it')
        try:
            return store.deserialize_cdr(self.data, self.msgtype)
        except SerdeError as exc:
            raise BagError(f'{self.topic}: the message logged at {self.timestamp} ns does not '
                           f'decode as {self.msgtype} ({_one_line(exc, 80)})') from None


def make_qos(reliability: str = 'reliable', durability: str = 'volatile',
             history: str = 'keep_last', depth: int = 10) -> Qos:
    """
    Build a rosbags QoS profile from policy names.

    :param reliability: ``reliable``, ``best_effort``, ... (rosbags enum names, any case)
    :param durability: ``volatile``, ``transient_local``, ...
    :param history: ``keep_last``, ``keep_all``, ...
    :param depth: history depth
    """
    zero = QosTime(0, 0)  # 0 = the policy's default ("infinite")
    return Qos(
        history=QosHistory[history.upper()],
        depth=int(depth),
        reliability=QosReliability[reliability.upper()],
        durability=QosDurability[durability.upper()],
        deadline=zero,
        lifespan=zero,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero,
        avoid_ros_namespace_conventions=False,
    )


class _HashingMcapWriter(McapWriter):
    """
    rosbags' MCAP storage plus ``topic_type_hash`` in each channel's metadata, and CRCs.

    rosbag2_storage_mcap (Jazzy) reads the type hash from this key when it indexes an MCAP file
    without ``metadata.yaml`` (``ros2 bag reindex``); ``metadata.yaml`` has it anyway.

    rosbags writes 0 ("not computed") for every CRC; this writer fills in each chunk's CRC when
    the chunk is written and the summary's CRC on close, as rosbag2's own MCAP writer does, so
    that a reader finds damaged bytes (:func:`check_mcap`). A kill between a chunk and its CRC
    leaves a CRC of 0: unchecked, not wrong.
    """

    def close_chunk(self) -> None:
        """Write the pending chunk (as rosbags does), then its CRC into its header."""
        crc = zlib.crc32(self.chunk.bio.getbuffer())
        start = self.bio.tell()
        super().close_chunk()
        end = self.bio.tell()
        self.bio.seek(start + 9 + 24)    # opcode, length, start and end time, size
        self.bio.write(struct.pack('<I', crc))
        self.bio.seek(end)

    def close(self, version: int, metadata: str) -> None:
        """Write summary and footer (as rosbags does), then the summary CRC into the footer."""
        super().close(version, metadata)
        with self.path.open('r+b') as f:
            footer = f.seek(-(9 + 20 + 8), os.SEEK_END)
            (summary_start,) = struct.unpack('<Q', f.read(9 + 8)[9:])
            if summary_start:
                f.seek(summary_start)
                crc = zlib.crc32(f.read(footer + 9 + 16 - summary_start))
                f.seek(footer + 9 + 16)
                f.write(struct.pack('<I', crc))

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """Add a channel record (same as rosbags, with one more metadata key)."""
        metadata = BytesIO()
        write_string(metadata, 'offered_qos_profiles')
        write_string(metadata, offered_qos_profiles)
        write_string(metadata, 'topic_type_hash')
        write_string(metadata, connection.digest)
        ext = connection.ext
        self.channels.append(McapChannel(connection.id, connection.msgtype, connection.topic,
                                         ext.serialization_format, metadata.getvalue()))
        self.channel_stats[connection.id] = 0
        write_channel(self.chunk.bio, self.channels[-1], self.schemas)


class _BagWriterImpl(Writer):
    STORAGE_PLUGINS = {StoragePlugin.MCAP: _HashingMcapWriter}


class BagWriter:
    """
    Write a rosbag2 MCAP bag; never overwrites, flushable, not thread-safe.

    :param path: the bag directory to create; it must not exist
    :raises BagError: the directory exists or cannot be created
    """

    def __init__(self, path: 'os.PathLike[str] | str') -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f'output {self.path} exists already; refusing to overwrite it '
                           f'(choose another output directory)')
        try:
            self._writer = _BagWriterImpl(self.path, version=9,
                                          storage_plugin=StoragePlugin.MCAP)
            self._writer.open()
            self._writer.storage.bio.flush()  # the MCAP header is on disk from the start
        except (WriterError, OSError) as exc:
            raise BagError(f'cannot create bag {self.path}: {exc}') from exc
        self._connections: Dict[Tuple[str, str], Connection] = {}
        self._pending = 0
        self.message_count = 0
        self.closed = False

    @property
    def mcap_path(self) -> Path:
        """Return the ``.mcap`` file inside the bag directory."""
        return self._writer.storage.path if self._writer.storage else (
            self.path / f'{self.path.name}.mcap')

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = (),
                  msgdef: Optional[str] = None, rihs01: Optional[str] = None) -> Connection:
        """
        Register a topic (once per topic and type) and return its connection.

        :param topic: fully qualified topic name
        :param msgtype: ROS type name, e.g. ``std_msgs/msg/String``
        :param qos: the offered QoS profiles of the topic's publishers
        :param msgdef: message definition (ros2msg); taken from the typestore if omitted
        :param rihs01: type description hash; taken from the typestore if omitted
        """
        key = (topic, msgtype)
        if key in self._connections:
            return self._connections[key]
        if msgdef is None or rihs01 is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=typestore(),
                                               offered_qos_profiles=list(qos))
        else:
            conn = self._writer.add_connection(topic, msgtype, msgdef=msgdef, rihs01=rihs01,
                                               offered_qos_profiles=list(qos))
        self._connections[key] = conn
        return conn

    def write(self, connection: Connection, timestamp: int, data: bytes) -> None:
        """Append one message (CDR bytes) at log time ``timestamp`` (ns)."""
        self._writer.write(connection, int(timestamp), data)
        self._pending += 1
        self.message_count += 1

    def flush(self) -> None:
        """Write the pending chunk and flush the file: a later kill loses nothing before this."""
        storage = self._writer.storage
        if storage is None:
            return
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()
        self._pending = 0

    def close(self) -> None:
        """Write the summary, footer and ``metadata.yaml``; idempotent."""
        if self.closed:
            return
        self.closed = True
        self._writer.close()

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def mcap_files(path: 'os.PathLike[str] | str') -> List[Path]:
    """Return the ``.mcap`` files of a bag directory (or the file itself)."""
    path = Path(path)
    if path.is_file():
        if path.suffix != '.mcap':
            raise BagError(f'{path}: not a bag (a bag is a directory with metadata.yaml and a '
                           '.mcap file)')
        return [path]
    if not path.is_dir():
        raise BagError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagError(f'{path}: no .mcap file in this directory; not a bag')
    return files


def _parse_qos(text: str) -> Optional[List[Qos]]:
    """Return the offered QoS profiles of a channel's metadata, or None if they do not parse."""
    parsed = _parse_qos_text(text)
    return None if parsed is None else list(parsed)


@functools.lru_cache(maxsize=256)
def _parse_qos_text(text: str) -> Optional[Tuple[Qos, ...]]:
    try:
        return tuple(parse_qos(text)) if text else ()
    except (ReaderError, KeyError, TypeError, ValueError, AttributeError, RecursionError):
        return None


@dataclasses.dataclass(frozen=True)
class McapCheck:
    """
    What :func:`check_mcap` found in one ``.mcap`` file.

    :param path: the file
    :param problems: the damage found (``chase bag-repair`` repairs it), the first found first
    :param foreign: why it is not a ROS 2 bag, if it is not (nothing to repair)
    :param chunks: chunks in the file
    :param damaged_chunks: chunks that fail their CRC or whose records do not parse
    :param crc_chunks: chunks that carry a CRC (and passed or failed it)
    :param topics: (topic, type, offered QoS as written, messages) of each channel
    """

    path: Path
    problems: Tuple[str, ...]
    foreign: Tuple[str, ...]
    chunks: int
    damaged_chunks: int
    crc_chunks: int
    topics: Tuple[Tuple[str, str, str, int], ...]

    @property
    def ok(self) -> bool:
        """Return True if the file is an intact ROS 2 MCAP file."""
        return not self.problems and not self.foreign

    def error(self, bag: 'os.PathLike[str] | str') -> BagError:
        """Return the one-line error that says what is wrong and what to do."""
        if self.foreign:
            return BagError(f'{self.path}: not a ROS 2 bag: {self.foreign[0]}')
        more = f' (and {len(self.problems) - 1} more problem(s))' if len(self.problems) > 1 else ''
        return BagError(f'{self.path}: {self.problems[0]}{more}; {_REPAIR.format(bag)}')


def _read_mcap(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise BagError(f'{path}: cannot read it ({exc.strerror or exc})') from None


def _checked(path: Path, scan: McapScan) -> McapCheck:
    counts = scan.channel_counts()
    problems = list(scan.problems)
    topics = []
    for ch in sorted(scan.channels.values(), key=lambda c: c.channel_id):
        schema = scan.schemas.get(ch.schema_id)
        qos = ch.metadata.get('offered_qos_profiles', '')
        if _parse_qos(qos) is None:
            problems.append(f'the offered QoS of topic {ch.topic} do not parse')
        topics.append((ch.topic, schema.name if schema else '', qos, counts.get(ch.channel_id, 0)))
    return McapCheck(path, tuple(problems), tuple(scan.foreign), len(scan.chunks),
                     scan.damaged_chunks, sum(1 for c in scan.chunks if c.crc), tuple(topics))


#: findings by (file, size, times, inode): a bag is opened more than once
_CHECKS: Dict[Tuple[Any, ...], Any] = {}


def _file_key(path: Path) -> Tuple[Any, ...]:
    """Return what changes when a file is rewritten, for :data:`_CHECKS`."""
    try:
        st = path.stat()
    except OSError as exc:
        raise BagError(f'{path}: cannot read it ({exc.strerror or exc})') from None
    return (str(path.resolve()), st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino)


def _remember(key: Tuple[Any, ...], value: Any) -> Any:
    if len(_CHECKS) >= 64:
        _CHECKS.clear()
    _CHECKS[key] = value
    return value


def check_mcap(path: 'os.PathLike[str] | str') -> McapCheck:
    """
    Check one ``.mcap`` file: every CRC it carries, and its structure.

    Reads the whole file (the result is kept while the file is unchanged).

    :param path: the file
    :raises BagError: it cannot be read at all (missing, a directory, no permission)
    """
    path = Path(path)
    key = _file_key(path)
    found = _CHECKS.get(key)
    return found if found is not None else _remember(
        key, _checked(path, scan_mcap(_read_mcap(path))))


def _metadata_text(bag: Path) -> None:
    """
    Check that ``metadata.yaml`` is there and is text; rosbags' reader parses it.

    rosbags reads the file with ``read_text()`` and would let a UnicodeDecodeError through.
    """
    meta = bag / 'metadata.yaml'
    fix = f'{_REPAIR.format(bag)} (it writes metadata.yaml from the .mcap file)'
    if not meta.exists():
        raise BagError(f'{bag}: no metadata.yaml; {fix}')
    try:
        meta.read_bytes().decode('utf-8')
    except UnicodeDecodeError:
        raise BagError(f'{meta}: not UTF-8 text (damaged); {fix}') from None
    except OSError as exc:
        raise BagError(f'{meta}: cannot read it ({exc.strerror or exc}); {fix}') from None


def _opened(reader: Reader) -> List[str]:
    """Return the names of the ``.mcap`` files rosbags' reader opened (those listed)."""
    storages = getattr(reader.storage, 'storages', None)   # a bag directory
    return [Path(s.path).name for s in storages] if storages is not None else []


def _check_agrees(bag: Path, reader: Reader, checks: Sequence[McapCheck]) -> None:
    """Check that ``metadata.yaml`` lists what the ``.mcap`` files hold (topic, QoS, count)."""
    fix = f'{_REPAIR.format(bag)} (it rewrites metadata.yaml from the .mcap file)'
    held: Dict[Tuple[str, str], List[Any]] = {}
    for check in checks:
        for topic, msgtype, qos, count in check.topics:
            entry = held.setdefault((topic, msgtype), [qos, 0])
            entry[1] += count
    listed = set()
    for conn in reader.connections:
        key = (conn.topic, conn.msgtype)
        listed.add(key)
        if key not in held:
            raise BagError(f'{bag / "metadata.yaml"}: lists {conn.topic} ({conn.msgtype}), '
                           f'which the .mcap file does not hold; {fix}')
        qos, count = held[key]
        if _parse_qos(qos) != list(conn.ext.offered_qos_profiles):
            raise BagError(f'{bag / "metadata.yaml"}: the QoS of {conn.topic} differ from the '
                           f'.mcap file; {fix}')
        if conn.msgcount != count:
            raise BagError(f'{bag / "metadata.yaml"}: {conn.topic} has {conn.msgcount} '
                           f'messages, the .mcap file {count}; {fix}')
    extra = [t for (t, ty), (_, n) in held.items() if n and (t, ty) not in listed]
    if extra:
        raise BagError(f'{bag / "metadata.yaml"}: does not list {extra[0]}, which the .mcap '
                       f'file holds; {fix}')


def open_reader(path: 'os.PathLike[str] | str') -> Reader:
    """
    Open a bag with rosbags' Reader once its files check.

    :param path: the bag directory (or a ``.mcap`` file)
    :raises BagError: no bag, a damaged ``.mcap`` file or ``metadata.yaml`` (the message says
        which, and to run ``chase bag-repair``), or not a ROS 2 bag
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    checks = {f.name: check_mcap(f) for f in mcap_files(path)}
    for check in checks.values():
        if not check.ok:
            raise check.error(path)
    if path.is_dir():
        _metadata_text(path)
    try:
        reader = Reader(path)
        reader.open()
    except READER_ERRORS as exc:
        # the .mcap files check, so what rosbags refuses is its metadata.yaml
        what = f'{path / "metadata.yaml"}: not usable' if path.is_dir() else \
            f'{path}: cannot read bag'
        raise BagError(f'{what} ({_one_line(exc)}); {_REPAIR.format(path)}') from None
    except RecursionError:    # ruamel's YAML parser recurses once per level of nesting
        raise BagError(f'{path / "metadata.yaml"}: not rosbag2 metadata (nested too deeply); '
                       f'{_REPAIR.format(path)}') from None
    if path.is_dir():
        try:
            _check_agrees(path, reader, [checks[n] for n in _opened(reader) if n in checks])
        except BagError:
            reader.close()
            raise
    return reader


def read_messages(path: 'os.PathLike[str] | str',
                  topics: Optional[Iterable[str]] = None) -> Iterator[BagMessage]:
    """
    Yield the messages of a bag in log-time order.

    :param path: the bag directory
    :param topics: fully qualified topic names to read (all if omitted)
    :raises BagError: see :func:`open_reader`
    """
    reader = open_reader(path)
    try:
        wanted = set(topics) if topics is not None else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if not conns:
            return            # rosbags reads every topic when given none
        try:
            for conn, timestamp, data in reader.messages(connections=conns):
                yield BagMessage(conn.topic, conn.msgtype, timestamp, bytes(data))
        except READER_ERRORS as exc:
            raise BagError(f'{path}: cannot read its messages ({_one_line(exc)}); '
                           f'{_REPAIR.format(path)}') from None
    finally:
        reader.close()


def bag_topics(path: 'os.PathLike[str] | str') -> Dict[str, Connection]:
    """
    Return topic name -> connection of a bag (first connection per topic).

    :raises BagError: see :func:`open_reader`
    """
    reader = open_reader(path)
    try:
        out: Dict[str, Connection] = {}
        for conn in reader.connections:
            out.setdefault(conn.topic, conn)
        return out
    finally:
        reader.close()


@dataclasses.dataclass(frozen=True)
class RepairReport:
    """
    What :func:`repair_bag` found and wrote.

    :param path: the repaired bag directory
    :param messages: messages recovered
    :param topics: topics recovered
    :param dropped_bytes: bytes of the damaged file that no good record covers (an incomplete
        tail, bytes skipped after a damaged record)
    :param was_valid: the bag was readable already and was left unchanged
    :param backup: where the damaged ``.mcap`` was moved (in-place repair)
    :param dropped_chunks: chunks dropped because they fail their CRC or do not parse
    :param dropped_messages: messages dropped because their channel cannot be kept (no schema,
        not CDR, no type hash for a type the typestore does not know)
    :param chunks: chunks found in the damaged file, good or not
    """

    path: Path
    messages: int
    topics: int
    dropped_bytes: int
    was_valid: bool = False
    backup: Optional[Path] = None
    dropped_chunks: int = 0
    dropped_messages: int = 0
    chunks: int = 0


@dataclasses.dataclass(frozen=True)
class Salvage:
    """
    What :func:`salvage_mcap` recovered from one ``.mcap`` file.

    :param schemas: the schema records
    :param channels: the channel records
    :param messages: (channel id, log time, CDR bytes) of every message in a good chunk
    :param dropped_bytes: bytes no good record covers
    :param dropped_chunks: chunks that fail their CRC or do not parse
    :param problems: the damage found
    :param chunks: chunks found, good or not
    """

    schemas: Tuple[Any, ...]
    channels: Tuple[Any, ...]
    messages: Tuple[Tuple[int, int, bytes], ...]
    dropped_bytes: int
    dropped_chunks: int
    problems: Tuple[str, ...]
    chunks: int = 0


def _ros_channel(ch: Any, schemas: Dict[int, Any]) -> bool:
    schema = schemas.get(ch.schema_id)
    return (ch.message_encoding == 'cdr' and schema is not None
            and schema.encoding in ('ros2msg', 'ros2idl'))


def salvage_mcap(path: 'os.PathLike[str] | str') -> Salvage:
    """
    Read what survived of a truncated or damaged MCAP file.

    Every chunk whose structure and CRC check is kept, those after a damaged record too; a
    chunk cut off by a kill or damaged is dropped whole.

    :raises BagError: not an MCAP file, or not a ROS 2 bag (no CDR channel with a ROS 2
        message definition)
    """
    path = Path(path)
    scan = scan_mcap(_read_mcap(path))
    if scan.profile is None and scan.foreign:
        raise BagError(f'{path}: not an MCAP file (bad magic); nothing to repair')
    ros = [ch for ch in scan.channels.values() if _ros_channel(ch, scan.schemas)]
    if (scan.channels and not ros) or (not scan.channels and scan.profile not in (None, 'ros2')):
        why = scan.foreign[0] if scan.foreign else 'no ROS 2 topic in it'
        raise BagError(f'{path}: not a ROS 2 bag ({why}); chase bag-repair repairs rosbag2 '
                       'MCAP bags only')
    for problem in scan.problems:
        logger.info('%s: %s', path, problem)
    messages = tuple((m.channel_id, m.log_time, m.data) for m in scan.all_messages())
    return Salvage(tuple(scan.schemas.values()), tuple(scan.channels.values()), messages,
                   scan.unusable, scan.damaged_chunks, tuple(scan.problems), len(scan.chunks))


def _valid_report(bag_dir: Path) -> RepairReport:
    """Return the report on a bag that reads and checks already (left unchanged)."""
    reader = open_reader(bag_dir)
    try:
        return RepairReport(bag_dir, reader.message_count, len(reader.topics), 0,
                            was_valid=True)
    finally:
        reader.close()


def _repair_target(bag_dir: Path, output: Optional['os.PathLike[str] | str']
                   ) -> Tuple[Path, Path, Optional[Path]]:
    """
    Return (the repaired bag, the directory to write, a scratch directory or None).

    In place, the new bag is written into a scratch directory beside the damaged one first, so
    a failure leaves the damaged bag as it was.
    """
    if output is not None:
        target = Path(output)
        if target.exists():
            raise BagError(f'output {target} exists already; refusing to overwrite it')
        return target, target, None
    scratch = bag_dir.parent / f'.{bag_dir.name}.repair-{os.getpid()}'
    if scratch.exists():
        shutil.rmtree(scratch)
    scratch.mkdir()
    return bag_dir, scratch / bag_dir.name, scratch


def _add_salvaged_topics(writer: BagWriter, salvage: Salvage) -> Dict[int, Connection]:
    """Register each usable salvaged channel with its type, type hash and offered QoS."""
    schema_by_id = {s.schema_id: s for s in salvage.schemas}
    known = typestore().fielddefs
    conns: Dict[int, Connection] = {}
    for ch in sorted(salvage.channels, key=lambda c: c.channel_id):
        if not _ros_channel(ch, schema_by_id):
            logger.warning('topic %s is not a ROS 2 (CDR) topic; dropped', ch.topic)
            continue
        schema = schema_by_id[ch.schema_id]
        qos = _parse_qos(ch.metadata.get('offered_qos_profiles', ''))
        if qos is None:
            logger.warning('topic %s: its offered QoS do not parse; recorded without', ch.topic)
            qos = []
        digest = ch.metadata.get('topic_type_hash')
        try:
            msgdef = schema.data.decode('utf-8')
        except UnicodeDecodeError:
            msgdef = None
        if digest and msgdef is not None:
            conns[ch.channel_id] = writer.add_topic(ch.topic, schema.name, qos,
                                                    msgdef=msgdef, rihs01=digest)
        elif schema.name in known:
            conns[ch.channel_id] = writer.add_topic(ch.topic, schema.name, qos)
        else:
            logger.warning('topic %s: type %s is unknown and has no type hash; dropped',
                           ch.topic, schema.name)
    return conns


def _write_salvaged(write_to: Path, salvage: Salvage) -> Tuple[int, int, int]:
    """Write what :func:`salvage_mcap` recovered as a new bag; return (messages, topics, lost)."""
    writer = BagWriter(write_to)
    conns = _add_salvaged_topics(writer, salvage)
    count = 0
    for cid, log_time, data in salvage.messages:
        if cid in conns:
            writer.write(conns[cid], log_time, data)
            count += 1
    writer.close()
    return count, len({c.topic for c in conns.values()}), len(salvage.messages) - count


def _swap_in(src: Path, bag_dir: Path, written: Path, scratch: Path) -> Path:
    """Keep the damaged file as ``<name>.mcap.damaged`` and move the repaired bag in place."""
    backup = src.with_name(src.name + '.damaged')
    src.replace(backup)
    for item in written.iterdir():
        item.replace(bag_dir / item.name)
    shutil.rmtree(scratch)
    return backup


def repair_bag(path: 'os.PathLike[str] | str',
               output: Optional['os.PathLike[str] | str'] = None) -> RepairReport:
    """
    Rewrite a bag whose writer was killed, or whose bytes are damaged, into a valid bag.

    A bag is valid when :func:`open_reader` takes it: its ``.mcap`` file passes every CRC it
    carries and the structure checks, and ``metadata.yaml`` agrees with it. Otherwise the
    messages of every good chunk are kept with their topics, types, type hashes and offered
    QoS; the incomplete tail and the damaged chunks are dropped, and ``metadata.yaml`` is
    written anew.

    :param path: the damaged bag directory (or its ``.mcap`` file)
    :param output: a new bag directory to write; if omitted the bag is repaired in place and the
        damaged file is kept beside it as ``<name>.mcap.damaged``
    :raises BagError: no bag, not an MCAP file, not a ROS 2 bag, or the output exists
    """
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    files = mcap_files(path)
    bag_dir = path.parent if path.is_file() else path
    if output is None:
        try:
            return _valid_report(bag_dir)
        except BagError as exc:
            logger.info('%s', exc)
    if len(files) != 1:
        raise BagError(f'{bag_dir}: expected one .mcap file, found {len(files)}')
    src = files[0]
    salvage = salvage_mcap(src)
    if not salvage.channels:
        # killed before the first flush: nothing was recorded yet, an empty bag says so
        logger.warning('%s: no complete chunk survived; the repaired bag is empty', src)
    target, write_to, scratch = _repair_target(bag_dir, output)
    try:
        count, topics, lost = _write_salvaged(write_to, salvage)
    except BaseException:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        raise
    backup = _swap_in(src, bag_dir, write_to, scratch) if scratch is not None else None
    return RepairReport(target, count, topics, salvage.dropped_bytes, backup=backup,
                        dropped_chunks=salvage.dropped_chunks, dropped_messages=lost,
                        chunks=salvage.chunks)
