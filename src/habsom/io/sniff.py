"""Recognise ROS bag and MCAP files by their first bytes, without importing ``rosbags``."""

from __future__ import annotations

from pathlib import Path

__all__ = ["looks_like_ros"]

_MAGICS = (b"#ROSBAG V", b"\x89MCAP", b"SQLite format 3\x00")
_SUFFIXES = (".bag", ".mcap", ".db3")


def looks_like_ros(path: Path) -> bool:
    """A ROS 1 bag, a bare MCAP, an SQLite3 bag file, or a ROS 2 bag directory.

    The suffix alone is enough, so that a damaged ``.bag`` is refused by the bag reader with
    a bag's error message rather than read as text.
    """
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    if path.suffix.lower() in _SUFFIXES:
        return True
    try:
        with path.open("rb") as fh:
            head = fh.read(16)
    except OSError:
        return False
    return head.startswith(_MAGICS)
