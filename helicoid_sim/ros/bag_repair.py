"""
Repair a rosbag2 bag (MCAP) cut short: a recorder killed, or a disk that filled up.

The MCAP format (mcap.dev/spec) is a sequence of records, each an opcode (1 byte), a length
(uint64, little-endian) and a body; a writer that dies leaves the file ending inside a record,
without the footer, and rosbag2 leaves metadata.yaml unwritten. ``repair_bag`` walks the
records that are whole, cuts the file after the last of them (what a record lost, at most the
chunk being written, as with rosbag2), ends it with a DataEnd record and a footer without a
summary section (readers then scan the file, as rosbags and the mcap library do), and writes
metadata.yaml (version 9, as Jazzy's rosbag2 does) from the schemas, channels and messages
found, so rosbags' AnyReader and ``bag.read_columns`` open the bag again. It needs only a
few KB of free space beyond what the cut frees, so a recorder on a full disk can run it too.

No rclpy here: rosbags and PyYAML only.

"""

from dataclasses import dataclass, field
from functools import lru_cache
import io
import os
import pathlib
import struct
from typing import BinaryIO, Dict, Tuple

MAGIC = b'\x89MCAP0\r\n'
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _DATA_END = 1, 2, 3, 4, 5, 6, 0x0F
_U16, _U32, _U64 = struct.Struct('<H'), struct.Struct('<I'), struct.Struct('<Q')
_OPEN_END = struct.Struct('<BQ')  # a record's opcode and length


class RepairError(Exception):
    """A bag that cannot be repaired: the message says which and why, in one line."""


@dataclass
class Salvage:
    """What the whole records of an MCAP file hold: its end, types, topics, message counts."""

    end: int = 0  # bytes: where the last whole record ends
    complete: bool = False  # whether the file ends with its DataEnd or footer record
    schemas: Dict[int, Tuple[str, str, bytes]] = field(default_factory=dict)  # name, enc, text
    channels: Dict[int, Tuple[int, str, str, bytes]] = field(default_factory=dict)
    counts: Dict[int, int] = field(default_factory=dict)  # channel id -> messages
    first_ns: int = 2 ** 63 - 1  # log time of the earliest message
    last_ns: int = 0  # log time of the latest message

    @property
    def message_count(self) -> int:
        """Return the number of whole messages."""
        return sum(self.counts.values())


def repair_bag(bag_dir) -> Salvage:
    """
    Make the bag in directory bag_dir readable again; return what it holds.

    The MCAP file is cut after its last whole record and closed (unless it is complete),
    and metadata.yaml is written from its records (replaced if it was there). Raises
    RepairError when bag_dir holds no MCAP file, several, one that is not MCAP, or one with
    compressed chunks; OSError when the files cannot be written.

    """
    path = pathlib.Path(bag_dir)
    if not path.is_dir():
        raise RepairError(f'{path}: no such bag directory')
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        found = ', '.join(f.name for f in files) or 'none'
        raise RepairError(f'{path}: expected one .mcap file, found {found}')
    mcap = files[0]
    with open(mcap, 'r+b') as stream:
        salvage = walk(stream, os.fstat(stream.fileno()).st_size)
        if not salvage.complete:
            stream.seek(salvage.end)
            stream.truncate()
            stream.write(_closing_records())
    write_metadata(path, mcap.name, salvage)
    return salvage


def walk(stream: BinaryIO, size: int) -> Salvage:
    """Return what the whole records of an MCAP stream of size bytes hold."""
    if stream.read(len(MAGIC)) != MAGIC:
        raise RepairError(f'{getattr(stream, "name", "file")}: not an MCAP file')
    salvage = Salvage(end=len(MAGIC))
    while salvage.end + _OPEN_END.size <= size:
        op, length = _OPEN_END.unpack(stream.read(_OPEN_END.size))
        if salvage.end + _OPEN_END.size + length > size:
            break  # the record the writer was in the middle of
        if op in (_DATA_END, _FOOTER):
            salvage.complete = True
            break
        body = stream.read(length)
        if op == _CHUNK:
            _read_chunk(body, salvage)
        else:
            _read_record(op, body, salvage)
        salvage.end += _OPEN_END.size + length
    return salvage


def _read_chunk(body: bytes, salvage: Salvage) -> None:
    """Read the records of a chunk: start, end, size, crc, compression, records."""
    reader = io.BytesIO(body)
    reader.seek(8 + 8 + 8 + 4)
    compression = _string(reader)
    if compression:
        raise RepairError(f'chunks compressed with {compression}: not supported')
    records = reader.read(_U64.unpack(reader.read(8))[0])
    offset = 0
    while offset + _OPEN_END.size <= len(records):
        op, length = _OPEN_END.unpack_from(records, offset)
        start = offset + _OPEN_END.size
        _read_record(op, records[start:start + length], salvage)
        offset = start + length


def _read_record(op: int, body: bytes, salvage: Salvage) -> None:
    """Take what metadata.yaml needs from one schema, channel or message record."""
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


def _string(reader: io.BytesIO) -> str:
    return _bytes(reader).decode('utf-8')


def _bytes(reader: io.BytesIO) -> bytes:
    return reader.read(_U32.unpack(reader.read(4))[0])


def _closing_records() -> bytes:
    """Return DataEnd (crc 0: not checked) and a footer with no summary, then the magic."""
    data_end = _OPEN_END.pack(_DATA_END, 4) + _U32.pack(0)
    footer = _OPEN_END.pack(_FOOTER, 20) + _U64.pack(0) + _U64.pack(0) + _U32.pack(0)
    return data_end + footer + MAGIC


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


def _topic_metadata(salvage: Salvage, key: int) -> dict:
    """Return a channel's topic_metadata: name, type, format, offered QoS, type hash."""
    from rosbags.rosbag2.metadata import dump_qos_v9
    from rosbags.rosbag2.storage_mcap import get_qos
    schema, topic, encoding, metadata = salvage.channels[key]
    msgtype = salvage.schemas.get(schema, ('',))[0]
    return {'name': topic, 'type': msgtype, 'serialization_format': encoding,
            'offered_qos_profiles': dump_qos_v9(get_qos(metadata)),
            'type_description_hash': _type_hash(msgtype)}


@lru_cache(maxsize=None)
def _type_hash(msgtype: str) -> str:
    """Return the RIHS01 hash of a Jazzy message type, or '' for a type rosbags lacks."""
    from rosbags.typesys import get_typestore, Stores
    typestore = get_typestore(Stores.ROS2_JAZZY)
    if msgtype not in typestore.fielddefs:
        return ''
    return typestore.hash_rihs01(msgtype)
