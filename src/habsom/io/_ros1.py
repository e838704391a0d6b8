"""A ROS 1 bag reader that tolerates one known flaw of real bags: a wrong index length field.

``rosbags``' :class:`~rosbags.rosbag1.Reader` reads each chunk's index-data records
(``IDXDATA``, op 4) on a fast path that asserts ``data_len == count * 12`` (one entry is
``time`` (8 bytes) + ``offset`` (4 bytes)). Some real bags declare a different ``data_len``
while holding exactly ``count`` 12-byte entries: the shared ``scan_tools_demo_big.bag`` says
20 bytes an entry. ROS's own ``rosbag`` never reads that field (it reads ``count`` entries and
goes on), so such bags play in ROS, while ``rosbags`` stops with a bare ``AssertionError``.

:class:`TolerantReader` reads the record the way ROS does and keeps a note of each
disagreement in :attr:`TolerantReader.repairs`. It accepts the ``count`` only where it is
consistent with the file: the entries must fit in the declared length and in the file, and
each entry's offset must lie inside its chunk; anything else is a
:class:`~rosbags.rosbag1.ReaderError` that says what is wrong.

Chunks compressed with ``bz2`` or ``lz4`` (as ``rosbag record --bz2`` / ``--lz4`` writes them)
index their messages by offsets into the *decompressed* chunk, whose length the chunk header
declares in its ``size`` field; offsets are checked against that length. An untrusted bag
cannot make the reader allocate without bound: a chunk that declares more than
:data:`MAX_CHUNK_BYTES` decompressed is refused when the bag is opened, and decompression
stops (with an error) at the declared size, so a small bag that expands to gigabytes costs
no more memory than the limit.
"""

from __future__ import annotations

import bz2
import functools
import os
import struct
from typing import Any

from rosbags.interfaces import MessageDefinition
from rosbags.rosbag1 import Reader, ReaderError
from rosbags.rosbag1.reader import Chunk, Header, IndexData, RecordType

__all__ = ["MAX_CHUNK_BYTES", "TolerantReader"]

#: Largest decompressed chunk read (bytes). ``rosbag record`` writes 768 KiB chunks by
#: default; ``--chunksize`` rarely goes beyond a few MiB.
MAX_CHUNK_BYTES = 256 * 2**20

_ENTRY = 12  # bytes: time (uint32 sec, uint32 nsec) + offset (uint32)
_OLD_HEADER = "MSG: roslib/Header\n"
_NEW_HEADER = "MSG: std_msgs/Header\n"


class TolerantReader(Reader):
    """:class:`rosbags.rosbag1.Reader` that reads index records as ROS's ``rosbag`` does."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.repairs: list[str] = []
        self.chunk_sizes: dict[int, int] = {}  # chunk position -> decompressed size

    def read_chunk(self) -> Chunk:
        """Read the chunk header at the current position, keeping its decompressed size."""
        bio = self.bio
        assert bio is not None
        pos = bio.tell()
        header = Header.read(bio, RecordType.CHUNK)
        compression = header.get_string("compression")
        size = header.get_uint32("size")
        (datasize,) = struct.unpack("<I", bio.read(4))
        datapos = bio.tell()
        bio.seek(datasize, os.SEEK_CUR)
        if compression not in ("none", "bz2", "lz4"):
            raise ReaderError(f"chunk at byte {pos}: compression {compression!r} is not supported")
        if compression == "none" and size != datasize:
            raise ReaderError(
                f"chunk at byte {pos}: uncompressed, but declares {size} bytes for "
                f"{datasize} bytes of data"
            )
        if size > MAX_CHUNK_BYTES:
            raise ReaderError(
                f"chunk at byte {pos} declares {size / 2**20:.0f} MiB decompressed, over the "
                f"limit of {MAX_CHUNK_BYTES / 2**20:.0f} MiB (habsom.io._ros1.MAX_CHUNK_BYTES)"
            )
        self.chunk_sizes[pos] = size
        return Chunk(datasize, datapos, functools.partial(_decompress, compression, size, pos))

    def open(self) -> None:
        """Open the bag, read its index, and rename ``roslib/Header`` in old definitions."""
        super().open()
        for k, conn in enumerate(self.connections):
            text = conn.msgdef.data
            if _OLD_HEADER in text:
                fixed = MessageDefinition(
                    conn.msgdef.format, text.replace(_OLD_HEADER, _NEW_HEADER)
                )
                self.connections[k] = conn._replace(msgdef=fixed)
                self.repairs.append(
                    f"topic {conn.topic}: definition uses the pre-2010 name roslib/Header "
                    "(read as std_msgs/Header, the same fields)"
                )

    def read_index_data(self, pos: int, indexes: dict[int, list[IndexData]]) -> None:
        """Read one ``IDXDATA`` record of the chunk at ``pos`` into ``indexes``."""
        bio = self.bio
        assert bio is not None
        start = bio.tell()
        header = Header.read(bio, RecordType.IDXDATA)
        ver = header.get_uint32("ver")
        if ver != 1:
            raise ReaderError(f"index record at byte {start}: version {ver} is not supported")
        conn = header.get_uint32("conn")
        count = header.get_uint32("count")
        (size,) = struct.unpack("<I", bio.read(4))
        need = count * _ENTRY
        if size != need:
            if size < need:
                raise ReaderError(
                    f"index record at byte {start} claims {count} entries of {_ENTRY} bytes "
                    f"({need} bytes) but declares only {size} bytes of data"
                )
            self.repairs.append(
                f"index record at byte {start}: data length field says {size} bytes for "
                f"{count} entries, the entries take {need} (read as ROS's rosbag does)"
            )
        buf = bio.read(need)
        if len(buf) != need:
            raise ReaderError(f"index record at byte {start} is cut short (file truncated)")
        chunk_size = self.chunk_sizes[pos]  # offsets count in the decompressed chunk
        index = indexes[conn]
        for sec, nsec, offset in struct.iter_unpack("<III", buf):
            if offset >= chunk_size:
                raise ReaderError(
                    f"index record at byte {start} points at offset {offset}, beyond its chunk "
                    f"of {chunk_size} bytes"
                )
            index.append(IndexData(sec * 10**9 + nsec, pos, offset))
        # The stream now stands after ``count`` entries, where ROS's rosbag stands too. Were
        # the record really ``size`` bytes long, the next header read would fail with a
        # ReaderError naming the record type it found, so a wrong guess cannot pass silently.


def _decompress(compression: str, size: int, pos: int, data: bytes) -> bytes:
    """The chunk at ``pos`` decompressed, at most ``size`` bytes, exactly ``size`` or an error."""
    if compression == "none":
        return data
    if compression == "bz2":
        dec: Any = bz2.BZ2Decompressor()
    else:
        from lz4.frame import LZ4FrameDecompressor  # type: ignore[import-untyped]

        dec = LZ4FrameDecompressor()
    try:
        out = dec.decompress(data, max_length=size + 1)
    except (OSError, ValueError, RuntimeError, EOFError) as exc:
        raise ReaderError(f"chunk at byte {pos}: corrupt {compression} data ({exc})") from None
    if len(out) != size:
        more = "more than" if len(out) > size else "fewer than"
        raise ReaderError(
            f"chunk at byte {pos}: {compression} data decompress to {more} the {size} bytes "
            "the chunk declares"
        )
    return bytes(out)
