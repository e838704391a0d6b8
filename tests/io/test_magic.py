"""Files named as bags but holding something else are refused by name, before any parser runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from habsom.errors import InputError
from habsom.io.formats import read_log


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("r.bag", b"\xb6garbage" * 40, "not a ROS 1 bag .* '#ROSBAG V2.0'"),
        ("r.mcap", b"#ROSBAG V2.0\n" + b"x" * 40, "not an MCAP file"),
        ("r.db3", b"hello", "not a ROS 2 SQLite3 bag"),
        ("e.bag", b"", "empty"),
    ],
)
def test_wrong_magic_named(tmp_path: Path, name: str, content: bytes, match: str) -> None:
    p = tmp_path / name
    p.write_bytes(content)
    with pytest.raises(InputError, match=match):
        read_log(p)
