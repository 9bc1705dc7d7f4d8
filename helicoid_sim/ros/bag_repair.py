"""
Repair a rosbag2 bag (MCAP) cut short: a recorder killed, a disk that filled up, a file cut.

The MCAP format (mcap.dev/spec) is a sequence of records, each an opcode (1 byte), a length
(uint64, little-endian) and a body: the data section (chunks of messages, each followed by
its message indexes), a DataEnd record, the summary (schemas, channels, chunk indexes,
statistics), and a footer. A writer that dies leaves the file ending inside a record, and a
copy cut short loses the footer; rosbag2 leaves metadata.yaml unwritten. ``repair_bag`` walks
the records that are whole, keeps the data section up to the last whole chunk (what is lost
is at most the chunk being written, as with rosbag2), ends it with new message indexes for
that chunk, a DataEnd, a summary of what it kept and a footer, and writes metadata.yaml
(version 9, as Jazzy's rosbag2 does). It then reads the bag back with the one reader of
bags (bag_reader.py) and raises RepairError unless every kept message is there. It needs
only the space of the summary beyond what the cut frees; on a disk with not even that, the
summary is left out (readers then scan the file).

No rclpy here: rosbags and PyYAML only.

"""

from dataclasses import dataclass, field
from functools import lru_cache
import io
import os
import pathlib
import struct
from typing import BinaryIO, Dict, List, Optional, Tuple
import zlib

MAGIC = b'\x89MCAP0\r\n'
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK = 1, 2, 3, 4, 5, 6
_MESSAGE_INDEX, _CHUNK_INDEX, _STATISTICS, _METADATA, _METADATA_INDEX = 7, 8, 11, 12, 13
_SUMMARY_OFFSET, _DATA_END = 14, 15
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_OPEN_END = struct.Struct('<BQ')  # a record's opcode and length
_FOOTER_SIZE = _OPEN_END.size + 20  # summary start, summary offset start, summary crc


class RepairError(Exception):
    """A bag that cannot be repaired: the message says which and why, in one line."""


@dataclass
class Chunk:
    """A whole chunk record: where it is, its times, its message indexes and messages."""

    start: int
    length: int  # bytes: the whole record, opcode and length included
    header: bytes  # message start and end time, uncompressed size, crc
    messages: List[Tuple[int, int, int]] = field(default_factory=list)  # the last chunk's:
    # (channel, log time, offset in the records), to write its message indexes again
    indexes: Dict[int, int] = field(default_factory=dict)  # channel -> message index offset
    index_length: int = 0  # bytes of the message index records after it


@dataclass
class Salvage:
    """What the whole records of an MCAP file hold, and what was lost."""

    end: int = 0  # bytes: where the kept data section ends
    complete: bool = False  # whether the file was whole (footer, summary) and read back
    schemas: Dict[int, Tuple[str, str, bytes]] = field(default_factory=dict)  # name, enc, text
    channels: Dict[int, Tuple[int, str, str, bytes]] = field(default_factory=dict)
    counts: Dict[int, int] = field(default_factory=dict)  # channel id -> messages
    first_ns: int = 2 ** 63 - 1  # log time of the earliest message
    last_ns: int = 0  # log time of the latest message
    chunks: List[Chunk] = field(default_factory=list)
    metadata: List[Tuple[int, int, str]] = field(default_factory=list)  # offset, length, name
    data_end: Optional[int] = None  # where the DataEnd record is, if it is whole
    lost: int = 0  # messages lost: exact when lost_exact, else a lower bound
    lost_exact: bool = False

    @property
    def message_count(self) -> int:
        """Return the number of whole messages."""
        return sum(self.counts.values())


def repair_bag(bag_dir) -> Salvage:
    """
    Make the bag in directory bag_dir readable again; return what it holds and lost.

    A complete MCAP file is left as it is; any other is cut after its last whole chunk and
    closed with a summary. metadata.yaml is written from the records (replaced if it was
    there). Raises RepairError, leaving the files as they were, when bag_dir holds no MCAP
    file, several, one that is not MCAP or holds no whole message, or one with compressed
    chunks; RepairError too when the repaired bag does not read back; OSError when the files
    cannot be written.

    """
    path = pathlib.Path(bag_dir)
    if not path.is_dir():
        raise RepairError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        found = ', '.join(f.name for f in files) or 'none'
        raise RepairError(f'{path}: expected one .mcap file, found {found}')
    mcap, old_metadata = files[0], _old_metadata(path)
    times = _times(path, mcap)
    cut_tail = None
    with open(mcap, 'r+b') as stream:
        size = os.fstat(stream.fileno()).st_size
        salvage = walk(stream, size)
        if not salvage.message_count:
            raise RepairError(f'{mcap}: no whole message in it: nothing to repair')
        _check_qos(mcap, salvage)  # before any write: a damaged profile leaves the file as it is
        if salvage.complete:
            salvage.complete = _ends_whole(stream, size, salvage)
        if not salvage.complete:
            cut_tail = _close(stream, salvage)
    _count_lost(salvage, old_metadata)
    write_metadata(path, mcap.name, salvage)
    problem = _read_back(path, salvage)
    if problem is not None:
        _put_back(path, mcap, cut_tail, old_metadata, times)
        raise RepairError(f'{path}: not readable after the repair: {problem}')
    return salvage


def walk(stream: BinaryIO, size: int) -> Salvage:
    """Return what the whole records of the data section of an MCAP stream hold."""
    if stream.read(len(MAGIC)) != MAGIC:
        raise RepairError(f'{getattr(stream, "name", "file")}: not an MCAP file')
    salvage = Salvage(end=len(MAGIC))
    while salvage.end + _OPEN_END.size <= size:
        op, length = _OPEN_END.unpack(stream.read(_OPEN_END.size))
        if salvage.end + _OPEN_END.size + length > size:
            if op == _CHUNK:  # the chunk being written: count what it lost
                salvage.lost = _messages_in(stream.read(size - stream.tell()))
            break
        if op in (_DATA_END, _FOOTER):
            salvage.complete, salvage.data_end = True, salvage.end
            break
        try:
            _read_top(op, stream.read(length), salvage)
        except (UnicodeDecodeError, struct.error):  # a text not UTF-8, a length past its body
            raise RepairError(f'{getattr(stream, "name", "file")}: the record at byte '
                              f'{salvage.end} is damaged, not cut short: not repairable'
                              ) from None
        salvage.end += _OPEN_END.size + length
    return salvage


def _read_top(op: int, body: bytes, salvage: Salvage) -> None:
    """Take in one whole record of the data section."""
    start, length = salvage.end, _OPEN_END.size + len(body)
    if op == _CHUNK:
        if salvage.chunks:  # only the last chunk's messages may be indexed again
            salvage.chunks[-1].messages.clear()
        chunk = Chunk(start, length, body[:28])
        _read_chunk(body, salvage, chunk)
        salvage.chunks.append(chunk)
    elif op == _MESSAGE_INDEX and salvage.chunks:
        chunk = salvage.chunks[-1]
        chunk.indexes[_U16.unpack_from(body)[0]] = start
        chunk.index_length += length
    elif op == _METADATA:
        salvage.metadata.append((start, length, _string(io.BytesIO(body))))
    else:
        _read_record(op, body, salvage)


def _chunk_records(body: bytes) -> bytes:
    """Return the records of a chunk: after start, end, size, crc, compression, length."""
    reader = io.BytesIO(body)
    reader.seek(8 + 8 + 8 + 4)
    compression = _string(reader)
    if compression:
        raise RepairError(f'chunks compressed with {compression}: not supported')
    return reader.read(_U64.unpack(reader.read(8))[0])


def _read_chunk(body: bytes, salvage: Salvage, chunk: Chunk) -> None:
    """Read the records of a whole chunk into salvage, and its messages into chunk."""
    records = _chunk_records(body)
    offset = 0
    while offset + _OPEN_END.size <= len(records):
        op, length = _OPEN_END.unpack_from(records, offset)
        start = offset + _OPEN_END.size
        message = _read_record(op, records[start:start + length], salvage)
        if message is not None:
            chunk.messages.append(message + (offset,))
        offset = start + length


def _messages_in(partial: bytes) -> int:
    """Return how many whole message records the readable part of a cut chunk holds."""
    records, count, offset = partial[8 + 8 + 8 + 4:], 0, 0
    if len(records) < 4:
        return 0
    offset = 4 + _U32.unpack_from(records)[0] + 8  # the compression string, records length
    while offset + _OPEN_END.size <= len(records):
        op, length = _OPEN_END.unpack_from(records, offset)
        offset += _OPEN_END.size + length
        count += op == _MESSAGE and offset <= len(records)
    return count


def _read_record(op: int, body: bytes, salvage: Salvage) -> Optional[Tuple[int, int]]:
    """Take in a schema, channel or message record; return (channel, log time) of a message."""
    reader = io.BytesIO(body)
    if op == _SCHEMA:
        key = _U16.unpack(reader.read(2))[0]
        salvage.schemas[key] = (_string(reader), _string(reader), _bytes(reader))
    elif op == _CHANNEL:
        key, schema = _U16.unpack(reader.read(2))[0], _U16.unpack(reader.read(2))[0]
        salvage.channels[key] = (schema, _string(reader), _string(reader), _bytes(reader))
        salvage.counts.setdefault(key, 0)
    elif op == _MESSAGE:
        channel = _U16.unpack(reader.read(2))[0]
        reader.seek(2 + 4)  # the sequence number
        log_time = _U64.unpack(reader.read(8))[0]
        salvage.counts[channel] = salvage.counts.get(channel, 0) + 1
        salvage.first_ns = min(salvage.first_ns, log_time)
        salvage.last_ns = max(salvage.last_ns, log_time)
        return channel, log_time
    return None


def _string(reader: io.BytesIO) -> str:
    return _bytes(reader).decode('utf-8')


def _bytes(reader: io.BytesIO) -> bytes:
    return reader.read(_U32.unpack(reader.read(4))[0])


def _ends_whole(stream: BinaryIO, size: int, salvage: Salvage) -> bool:
    """Return whether the file has its footer and end magic after a whole DataEnd."""
    if salvage.data_end is None or size < salvage.data_end + _FOOTER_SIZE + len(MAGIC):
        return False
    stream.seek(size - _FOOTER_SIZE - len(MAGIC))
    tail = stream.read()
    summary_start = _U64.unpack_from(tail, _OPEN_END.size)[0]
    return (tail[-len(MAGIC):] == MAGIC and tail[:_OPEN_END.size] == _OPEN_END.pack(_FOOTER, 20)
            and (summary_start == 0 or salvage.data_end < summary_start < size))


def _close(stream: BinaryIO, salvage: Salvage) -> Tuple[int, bytes]:
    """
    Cut the file after its last whole chunk and end it: indexes, summary, footer.

    Return where it was cut and the bytes cut off, which put the file back as it was. They
    are at most a chunk and its records, and keeping them in memory needs no disk space.

    """
    chunk = salvage.chunks[-1] if salvage.chunks else None
    cut = salvage.data_end if salvage.data_end is not None else salvage.end
    records = b''
    if chunk is not None and salvage.data_end is None:
        # The cut may have taken some of its message indexes: write them all again.
        cut = chunk.start + chunk.length
        records, chunk.indexes, chunk.index_length = _message_indexes(chunk, cut)
    salvage.metadata = [m for m in salvage.metadata if m[0] + m[1] <= cut]
    salvage.end = cut + len(records)
    ending = records + _data_end()
    stream.seek(cut)
    tail = stream.read()
    try:
        stream.seek(cut)
        stream.truncate()
        stream.write(ending + _summary(salvage, salvage.end + len(_data_end())))
        stream.flush()
    except OSError:  # a full disk: the ending without a summary is a few bytes
        stream.seek(cut)
        stream.truncate()
        stream.write(ending + _footer(0, 0, b'') + MAGIC)
        stream.flush()
    return cut, tail


def _record(op: int, body: bytes) -> bytes:
    return _OPEN_END.pack(op, len(body)) + body


def _message_indexes(chunk: Chunk, at: int) -> Tuple[bytes, Dict[int, int], int]:
    """Return the message index records of a chunk written at byte at, their offsets, length."""
    by_channel: Dict[int, List[Tuple[int, int]]] = {}
    for channel, log_time, offset in chunk.messages:
        by_channel.setdefault(channel, []).append((log_time, offset))
    out, offsets = b'', {}
    for channel, entries in sorted(by_channel.items()):
        offsets[channel] = at + len(out)
        pairs = b''.join(_U64.pack(t) + _U64.pack(o) for t, o in entries)
        out += _record(_MESSAGE_INDEX, _U16.pack(channel) + _U32.pack(len(pairs)) + pairs)
    return out, offsets, len(out)


def _data_end() -> bytes:
    return _record(_DATA_END, _U32.pack(0))  # crc 0: not computed


def _mcap_string(text: str) -> bytes:
    data = text.encode('utf-8')
    return _U32.pack(len(data)) + data


def _mcap_bytes(data: bytes) -> bytes:
    return _U32.pack(len(data)) + data


def _summary(salvage: Salvage, start: int) -> bytes:
    """Return the summary section, its offsets, the footer and the magic, starting at start."""
    groups = [
        (_SCHEMA, [_record(_SCHEMA, _U16.pack(key) + _mcap_string(name) + _mcap_string(enc)
                           + _mcap_bytes(text))
                   for key, (name, enc, text) in sorted(salvage.schemas.items())]),
        (_CHANNEL, [_record(_CHANNEL, _U16.pack(key) + _U16.pack(schema) + _mcap_string(topic)
                            + _mcap_string(enc) + _mcap_bytes(meta))
                    for key, (schema, topic, enc, meta) in sorted(salvage.channels.items())]),
        (_CHUNK_INDEX, [_record(_CHUNK_INDEX, _chunk_index(chunk)) for chunk in salvage.chunks]),
        (_METADATA_INDEX, [_record(_METADATA_INDEX, _U64.pack(offset) + _U64.pack(length)
                                   + _mcap_string(name))
                           for offset, length, name in salvage.metadata]),
        (_STATISTICS, [_record(_STATISTICS, _statistics(salvage))]),
    ]
    summary, offsets = b'', b''
    for op, records in groups:
        group = b''.join(records)
        if group:
            offsets += _record(_SUMMARY_OFFSET, bytes([op]) + _U64.pack(start + len(summary))
                               + _U64.pack(len(group)))
            summary += group
    return _footer(start, start + len(summary), summary + offsets) + MAGIC


def _footer(summary_start: int, offsets_start: int, summary: bytes) -> bytes:
    """Return the summary, then a footer with the crc of it and of the two offsets (0: none)."""
    head = summary + _OPEN_END.pack(_FOOTER, 20) + _U64.pack(summary_start)
    head += _U64.pack(offsets_start)
    return head + _U32.pack(zlib.crc32(head) if summary_start else 0)


def _chunk_index(chunk: Chunk) -> bytes:
    """Return a chunk index body: times, where it is, its message indexes, its sizes."""
    start_ns, end_ns, uncompressed = struct.unpack_from('<QQQ', chunk.header)
    indexes = b''.join(_U16.pack(c) + _U64.pack(o) for c, o in sorted(chunk.indexes.items()))
    compressed = chunk.length - _OPEN_END.size - (8 + 8 + 8 + 4 + 4 + 8)
    return (struct.pack('<QQQQ', start_ns, end_ns, chunk.start, chunk.length)
            + _U32.pack(len(indexes)) + indexes + _U64.pack(chunk.index_length)
            + _mcap_string('') + _U64.pack(compressed) + _U64.pack(uncompressed))


def _statistics(salvage: Salvage) -> bytes:
    """Return the statistics body: counts, message times, messages per channel."""
    counts = b''.join(_U16.pack(c) + _U64.pack(n) for c, n in sorted(salvage.counts.items()))
    count = salvage.message_count
    return (_U64.pack(count) + _U16.pack(len(salvage.schemas))
            + struct.pack('<IIII', len(salvage.channels), 0, len(salvage.metadata),
                          len(salvage.chunks))
            + _U64.pack(salvage.first_ns if count else 0) + _U64.pack(salvage.last_ns)
            + _U32.pack(len(counts)) + counts)


def _old_metadata(path: pathlib.Path) -> Optional[bytes]:
    """Return the bytes of path/metadata.yaml, or None when there is none to read."""
    try:
        return (path / 'metadata.yaml').read_bytes()
    except OSError:
        return None


def _times(path: pathlib.Path, mcap: pathlib.Path) -> dict:
    """Return {path: (atime, mtime) in ns} of the bag's files, then of its directory."""
    items = [path / 'metadata.yaml', mcap, path]
    return {item: (info.st_atime_ns, info.st_mtime_ns)
            for item, info in ((item, _stat(item)) for item in items) if info is not None}


def _stat(path: pathlib.Path):
    """Return os.stat of path, or None when it is not there."""
    try:
        return path.stat()
    except OSError:
        return None


def _count_lost(salvage: Salvage, old_metadata: Optional[bytes]) -> None:
    """Count the messages lost from metadata.yaml's count, when it had one; else a bound."""
    if salvage.complete:
        salvage.lost, salvage.lost_exact = 0, True
        return
    import yaml
    try:
        total = yaml.safe_load(old_metadata)['rosbag2_bagfile_information']['message_count']
    except Exception:  # no metadata.yaml, or not one of rosbag2's: no total to count from
        return
    if isinstance(total, int) and total >= salvage.message_count:
        salvage.lost, salvage.lost_exact = total - salvage.message_count, True


def _read_back(path: pathlib.Path, salvage: Salvage) -> Optional[str]:
    """Read every message back (bag_reader.py); return what is wrong, or None."""
    from helicoid_sim.ros.bag_reader import BagError, count_messages
    try:
        count = count_messages(path)
    except BagError as error:
        return str(error)
    if count != salvage.message_count:
        return f'{count} of its {salvage.message_count} messages read back'
    return None


def _put_back(path: pathlib.Path, mcap: pathlib.Path, cut_tail, old_metadata,
              times: dict) -> None:
    """
    Put the MCAP file and metadata.yaml back as they were, bytes and times (``_times``).

    The directory's times go back last, since the writes in it changed them.

    """
    if cut_tail is not None:
        cut, tail = cut_tail
        with open(mcap, 'r+b') as stream:
            stream.seek(cut)
            stream.truncate()
            stream.write(tail)
    if old_metadata is None:
        (path / 'metadata.yaml').unlink()
    else:
        (path / 'metadata.yaml').write_bytes(old_metadata)
    for item, (atime_ns, mtime_ns) in times.items():
        os.utime(item, ns=(atime_ns, mtime_ns))


def write_metadata(bag_dir: pathlib.Path, mcap_name: str, salvage: Salvage) -> None:
    """Write bag_dir/metadata.yaml (rosbag2 version 9, as rosbags writes it) for salvage."""
    import yaml
    count = salvage.message_count
    start = salvage.first_ns if count else 0
    duration = salvage.last_ns - salvage.first_ns if count else 0
    info = {
        'version': 9, 'storage_identifier': 'mcap', 'relative_file_paths': [mcap_name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': _topic_metadata(salvage, key), 'message_count': salvage.counts[key]}
            for key in sorted(salvage.channels)],
        'compression_format': '', 'compression_mode': '',
        'files': [{'path': mcap_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': None, 'ros_distro': 'rosbags',
    }
    text = yaml.safe_dump({'rosbag2_bagfile_information': info}, default_flow_style=False)
    temp = bag_dir / 'metadata.yaml.tmp'
    temp.write_text(text, encoding='utf-8')
    os.replace(temp, bag_dir / 'metadata.yaml')


def _check_qos(mcap: pathlib.Path, salvage: Salvage) -> None:
    """Raise RepairError when a channel's offered QoS profiles do not parse."""
    for _schema, topic, _encoding, metadata in salvage.channels.values():
        try:
            _offered_qos(metadata)
        except Exception as error:  # rosbags' parser raises its ReaderError, or a KeyError
            # rosbags' reader parses these profiles too, so no repair here makes it readable.
            raise RepairError(f'{mcap}: the QoS profiles of {topic} are damaged '
                              f'({type(error).__name__}): not repairable') from None


def _offered_qos(metadata: bytes) -> list:
    """Return the offered QoS profiles of a channel's metadata, parsed as rosbags reads them."""
    from rosbags.rosbag2.storage_mcap import get_qos
    return get_qos(metadata)


def _topic_metadata(salvage: Salvage, key: int) -> dict:
    """Return a channel's topic_metadata: name, type, format, offered QoS, type hash."""
    from rosbags.rosbag2.metadata import dump_qos_v9
    schema, topic, encoding, metadata = salvage.channels[key]
    msgtype = salvage.schemas.get(schema, ('',))[0]
    return {'name': topic, 'type': msgtype, 'serialization_format': encoding,
            'offered_qos_profiles': dump_qos_v9(_offered_qos(metadata)),
            'type_description_hash': _type_hash(msgtype)}


@lru_cache(maxsize=None)
def _type_hash(msgtype: str) -> str:
    """Return the RIHS01 hash of a Jazzy message type, or '' for a type rosbags lacks."""
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_JAZZY)
    if msgtype not in typestore.fielddefs:
        return ''
    return typestore.hash_rihs01(msgtype)
