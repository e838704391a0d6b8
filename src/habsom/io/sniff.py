"""Recognise ROS bag and MCAP files by their first bytes, without importing ``rosbags``.

Every sniff reads a bounded head of a regular file (streams are refused before, by
:func:`habsom.io.files.check_input`): at most 16 bytes here, and a text format's lines at most
:data:`SNIFF_CHARS` characters each.
"""

from __future__ import annotations

from pathlib import Path

from habsom.errors import InputError

__all__ = ["SNIFF_CHARS", "check_magic", "looks_like_ros"]

#: Longest line a text format's sniff reads (characters): a file without line ends is not
#: read whole to be recognised.
SNIFF_CHARS = 64 * 1024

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


_EXPECTED = {
    ".bag": (b"#ROSBAG V2.0\n", "a ROS 1 bag (version 2.0)", "'#ROSBAG V2.0'"),
    ".mcap": (b"\x89MCAP0\r\n", "an MCAP file", "the MCAP magic bytes"),
    ".db3": (b"SQLite format 3\x00", "a ROS 2 SQLite3 bag", "'SQLite format 3'"),
}


def check_magic(path: Path) -> None:
    """Raise :class:`~habsom.errors.InputError` when a ``.bag``/``.mcap``/``.db3`` file lacks its format's magic."""
    if path.is_dir() or path.suffix.lower() not in _EXPECTED:
        return
    magic, what, shown = _EXPECTED[path.suffix.lower()]
    with path.open("rb") as fh:
        head = fh.read(len(magic))
    if not head:
        raise InputError(f"{path}: the file is empty, not {what}")
    if head != magic:
        raise InputError(f"{path}: not {what}: it does not begin with {shown}")
