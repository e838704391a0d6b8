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
"""

from __future__ import annotations

import struct
from typing import Any

from rosbags.interfaces import MessageDefinition
from rosbags.rosbag1 import Reader, ReaderError
from rosbags.rosbag1.reader import Header, IndexData, RecordType

__all__ = ["TolerantReader"]

_ENTRY = 12  # bytes: time (uint32 sec, uint32 nsec) + offset (uint32)
_OLD_HEADER = "MSG: roslib/Header\n"
_NEW_HEADER = "MSG: std_msgs/Header\n"


class TolerantReader(Reader):
    """:class:`rosbags.rosbag1.Reader` that reads index records as ROS's ``rosbag`` does."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.repairs: list[str] = []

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
        chunk = self.chunks[pos]
        index = indexes[conn]
        for sec, nsec, offset in struct.iter_unpack("<III", buf):
            if offset >= chunk.datasize:
                raise ReaderError(
                    f"index record at byte {start} points at offset {offset}, beyond its chunk "
                    f"of {chunk.datasize} bytes"
                )
            index.append(IndexData(sec * 10**9 + nsec, pos, offset))
        # The stream now stands after ``count`` entries, where ROS's rosbag stands too. Were
        # the record really ``size`` bytes long, the next header read would fail with a
        # ReaderError naming the record type it found, so a wrong guess cannot pass silently.
