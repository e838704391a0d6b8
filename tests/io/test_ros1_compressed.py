"""Compressed ROS 1 bags (bz2, lz4, as ``rosbag record`` writes them) and decompression bombs."""

from __future__ import annotations

import bz2
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from habsom.errors import InputError
from habsom.io import read_log
from habsom.io._ros1 import MAX_CHUNK_BYTES
from tests.io.bags import laser_scan

T0 = 1_700_000_000 * 10**9
DT = 100_000_000


def write_laser_bag(path: Path, scans: np.ndarray, compression: str | None, chunk: int) -> None:
    """LaserScans over -2..2 rad; ``chunk`` bytes per chunk (small: several chunks)."""
    ts: Any = get_typestore(Stores.ROS1_NOETIC)
    Scan = ts.types["sensor_msgs/msg/LaserScan"]
    w = Writer(path)
    if compression == "bz2":
        w.set_compression(Writer.CompressionFormat.BZ2)
    elif compression == "lz4":
        w.set_compression(Writer.CompressionFormat.LZ4)
    w.chunk_threshold = chunk
    with w:
        conn = w.add_connection("/scan", Scan.__msgtype__, typestore=ts)
        for i, r in enumerate(scans):
            t = T0 + i * DT
            w.write(conn, t, ts.serialize_ros1(laser_scan(ts, t, r, seq=i), Scan.__msgtype__))


@pytest.fixture(scope="module")
def scans() -> np.ndarray:
    return np.random.default_rng(3).uniform(0.2, 4.5, size=(60, 64)).astype(np.float32)


@pytest.mark.parametrize("compression", ["bz2", "lz4"])
def test_compressed_bags_read_like_the_uncompressed_one(
    tmp_path: Path, scans: np.ndarray, compression: str
) -> None:
    plain, packed = tmp_path / "plain.bag", tmp_path / f"{compression}.bag"
    write_laser_bag(plain, scans, None, 4096)
    write_laser_bag(packed, scans, compression, 4096)
    assert packed.stat().st_size != plain.stat().st_size
    a, b = read_log(plain), read_log(packed)
    assert len(a.values) == len(scans) == len(b.values)
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.stamp_ns, b.stamp_ns)


def _chunk_size_field(path: Path) -> int:
    """Byte position of the first chunk header's ``size`` value."""
    data = path.read_bytes()
    k = data.index(b"size=")
    return k + len(b"size=")


def test_a_chunk_declaring_more_than_the_limit_is_refused(tmp_path: Path) -> None:
    """A 3 GB declaration is refused on opening, before anything is decompressed."""
    bag = tmp_path / "bomb.bag"
    write_laser_bag(bag, np.ones((5, 8), dtype=np.float32), "bz2", 1 << 20)
    raw = bytearray(bag.read_bytes())
    k = _chunk_size_field(bag)
    raw[k : k + 4] = struct.pack("<I", 3 * 10**9)
    bag.write_bytes(bytes(raw))
    with pytest.raises(InputError, match=r"declares 2861 MiB decompressed, over the limit"):
        read_log(bag)


def test_chunk_data_expanding_beyond_its_declaration_is_stopped(tmp_path: Path) -> None:
    """A chunk whose bz2 data (a bomb, same length) expand far beyond its declared size."""
    bag = tmp_path / "bomb.bag"
    noise = np.random.default_rng(0).uniform(0.2, 4.5, size=(40, 64)).astype(np.float32)
    write_laser_bag(bag, noise, "bz2", 1 << 20)
    raw = bag.read_bytes()
    start = raw.index(b"BZh")  # the chunk's bz2 stream
    (datasize,) = struct.unpack("<I", raw[start - 4 : start])
    bomb = bz2.compress(b"\0" * (MAX_CHUNK_BYTES // 8))  # 32 MiB from about 100 bytes
    assert len(bomb) < datasize
    bag.write_bytes(raw[:start] + bomb.ljust(datasize, b"\0") + raw[start + datasize :])
    with pytest.raises(InputError, match="decompress to more than"):
        read_log(bag)


def test_corrupt_compressed_data_is_one_line(tmp_path: Path) -> None:
    bag = tmp_path / "bad.bag"
    write_laser_bag(bag, np.ones((5, 8), dtype=np.float32), "lz4", 1 << 20)
    raw = bytearray(bag.read_bytes())
    k = raw.index(b"\x04\x22\x4d\x18")  # the LZ4 frame magic
    raw[k + 20 : k + 60] = b"\xff" * 40
    bag.write_bytes(bytes(raw))
    with pytest.raises(InputError, match=r"bad\.bag"):
        read_log(bag)
