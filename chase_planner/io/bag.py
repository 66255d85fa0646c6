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
"""

import dataclasses
from io import BytesIO
import logging
import os
from pathlib import Path
import shutil
import struct
from typing import Any, Dict, Iterable, Iterator, List, Optional, Sequence, Tuple

from chase_planner.errors import UsageError
from rosbags.interfaces import Connection, Qos, QosDurability, QosHistory, QosLiveliness
from rosbags.interfaces import QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError, WriterError
from rosbags.rosbag2.metadata import parse_qos
from rosbags.rosbag2.storage_mcap import Channel as McapChannel
from rosbags.rosbag2.storage_mcap import McapWriter, write_channel, write_string
from rosbags.typesys import get_typestore, Stores

__all__ = ['BagError', 'BagMessage', 'BagWriter', 'RepairReport', 'bag_topics', 'make_qos',
           'mcap_files', 'open_reader', 'read_messages', 'repair_bag', 'salvage_mcap',
           'typestore']

logger = logging.getLogger(__name__)

MCAP_MAGIC = b'\x89MCAP0\r\n'
_OP_HEADER = 0x01
_OP_FOOTER = 0x02
_OP_CHUNK = 0x06
_OP_DATA_END = 0x0F

_TYPESTORE = None


def typestore() -> Any:
    """Get the ROS 2 Jazzy typestore, created once."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


class BagError(UsageError):
    """A bag that cannot be written, read or repaired; the message says why."""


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
        """Deserialize the CDR bytes with the Jazzy typestore."""
        return typestore().deserialize_cdr(self.data, self.msgtype)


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
    rosbags' MCAP storage plus ``topic_type_hash`` in each channel's metadata.

    rosbag2_storage_mcap (Jazzy) reads the type hash from this key when it indexes an MCAP file
    without ``metadata.yaml`` (``ros2 bag reindex``); ``metadata.yaml`` has it anyway.
    """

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
        return [path]
    if not path.is_dir():
        raise BagError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if not files:
        raise BagError(f'{path}: no .mcap file in this directory')
    return files


def open_reader(path: 'os.PathLike[str] | str') -> Reader:
    """Open a bag with rosbags' Reader, turning its errors into :class:`BagError`."""
    path = Path(path)
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    try:
        reader = Reader(path)
        reader.open()
    except (ReaderError, FileNotFoundError) as exc:
        raise BagError(f'{path}: cannot read bag ({exc}); if the recorder was killed, '
                       f'run: chase bag-repair {path}') from exc
    return reader


def read_messages(path: 'os.PathLike[str] | str',
                  topics: Optional[Iterable[str]] = None) -> Iterator[BagMessage]:
    """
    Yield the messages of a bag in log-time order.

    :param path: the bag directory
    :param topics: fully qualified topic names to read (all if omitted)
    """
    reader = open_reader(path)
    try:
        wanted = set(topics) if topics is not None else None
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, timestamp, data in reader.messages(connections=conns):
            yield BagMessage(conn.topic, conn.msgtype, timestamp, bytes(data))
    finally:
        reader.close()


def bag_topics(path: 'os.PathLike[str] | str') -> Dict[str, Connection]:
    """Return topic name -> connection of a bag (first connection per topic)."""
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
    :param dropped_bytes: bytes of the damaged file that were not usable (an incomplete tail)
    :param was_valid: the bag was readable already and was left unchanged
    :param backup: where the damaged ``.mcap`` was moved (in-place repair)
    """

    path: Path
    messages: int
    topics: int
    dropped_bytes: int
    was_valid: bool = False
    backup: Optional[Path] = None


def _complete_prefix(data: bytes) -> Tuple[int, bool]:
    """Return (end offset of the last complete top-level record, footer seen)."""
    if not data.startswith(MCAP_MAGIC):
        raise BagError('not an MCAP file (bad magic)')
    pos = len(MCAP_MAGIC)
    end = pos
    while pos + 9 <= len(data):
        op = data[pos]
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        nxt = pos + 9 + length
        if nxt > len(data):
            break
        if op == _OP_FOOTER:
            return nxt, True
        pos = end = nxt
    return end, False


def salvage_mcap(path: 'os.PathLike[str] | str'
                 ) -> Tuple[list, list, List[Tuple[int, int, bytes]], int]:
    """
    Read what survived of a (possibly truncated) MCAP file.

    Only complete top-level records are used, so a chunk cut off by a kill is dropped whole.

    :returns: (schemas, channels, messages as (channel id, log time, data), unusable tail bytes)
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    data = Path(path).read_bytes()
    end, _ = _complete_prefix(data)
    schemas: Dict[int, Any] = {}
    channels: Dict[int, Any] = {}
    messages: List[Tuple[int, int, bytes]] = []
    reader = StreamReader(BytesIO(data[:end]), validate_crcs=True)
    try:
        for record in reader.records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                messages.append((record.channel_id, record.log_time, bytes(record.data)))
    except (McapError, struct.error, EOFError):
        pass  # the end of the usable prefix (no footer after a kill)
    return list(schemas.values()), list(channels.values()), messages, len(data) - end


def _is_readable(path: Path) -> bool:
    try:
        reader = Reader(path)
        reader.open()
        reader.close()
        return True
    except (ReaderError, OSError, KeyError, ValueError):
        return False


def _valid_report(bag_dir: Path) -> RepairReport:
    """Return the report on a bag that is readable already (left unchanged)."""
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


def _add_salvaged_topics(writer: BagWriter, schemas: list, channels: list
                         ) -> Dict[int, Connection]:
    """Register each salvaged channel with its type, type hash and offered QoS."""
    schema_by_id = {s.id: s for s in schemas}
    conns: Dict[int, Connection] = {}
    for ch in sorted(channels, key=lambda c: c.id):
        schema = schema_by_id.get(ch.schema_id)
        if schema is None:
            logger.warning('channel %s has no schema; dropped', ch.topic)
            continue
        qos = parse_qos(ch.metadata.get('offered_qos_profiles', '')) \
            if ch.metadata.get('offered_qos_profiles') else []
        digest = ch.metadata.get('topic_type_hash')
        msgdef = schema.data.decode() if digest else None
        conns[ch.id] = writer.add_topic(ch.topic, schema.name, qos, msgdef=msgdef,
                                        rihs01=digest)
    return conns


def _write_salvaged(write_to: Path, schemas: list, channels: list,
                    messages: List[Tuple[int, int, bytes]]) -> Tuple[int, int]:
    """Write what :func:`salvage_mcap` recovered as a new bag; return (messages, topics)."""
    writer = BagWriter(write_to)
    conns = _add_salvaged_topics(writer, schemas, channels)
    count = 0
    for cid, log_time, data in messages:
        if cid in conns:
            writer.write(conns[cid], log_time, data)
            count += 1
    writer.close()
    return count, len(conns)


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
    Rewrite a bag whose writer was killed into a valid bag.

    The messages of every complete chunk are kept with their topics, types, type hashes and
    offered QoS; the incomplete tail is dropped.

    :param path: the damaged bag directory (or its ``.mcap`` file)
    :param output: a new bag directory to write; if omitted the bag is repaired in place and the
        damaged file is kept beside it as ``<name>.mcap.damaged``
    :raises BagError: nothing usable, or the output exists
    """
    path = Path(path)
    bag_dir = path.parent if path.is_file() else path
    files = mcap_files(path)
    if output is None and _is_readable(bag_dir):
        return _valid_report(bag_dir)
    if len(files) != 1:
        raise BagError(f'{bag_dir}: expected one .mcap file, found {len(files)}')
    src = files[0]
    schemas, channels, messages, dropped = salvage_mcap(src)
    if not channels:
        # killed before the first flush: nothing was recorded yet, an empty bag says so
        logger.warning('%s: no complete chunk survived; the repaired bag is empty', src)
    target, write_to, scratch = _repair_target(bag_dir, output)
    try:
        count, topics = _write_salvaged(write_to, schemas, channels, messages)
    except BaseException:
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        raise
    backup = _swap_in(src, bag_dir, write_to, scratch) if scratch is not None else None
    return RepairReport(target, count, topics, dropped, backup=backup)
