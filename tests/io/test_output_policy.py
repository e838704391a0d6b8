"""The output policy: outputs checked before any work, written whole, never over what they must not."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from habsom._atomic import OutputError, _temp_name, atomic_path, check_outputs, clean_stale


def _write(target: Path, text: str) -> None:
    with atomic_path(target) as tmp:
        tmp.write_text(text)


def test_output_that_is_the_input_is_refused(tmp_path: Path) -> None:
    src = tmp_path / "in.csv"
    src.write_text("a\n1\n")
    with pytest.raises(OutputError, match="also an input"):
        check_outputs([src], inputs=[src])
    link = tmp_path / "link.csv"
    link.symlink_to(src)
    with pytest.raises(OutputError, match="also an input"):
        check_outputs([link], inputs=[src])
    hard = tmp_path / "hard.csv"
    os.link(src, hard)
    with pytest.raises(OutputError, match="also an input"):
        check_outputs([hard], inputs=[src])
    with pytest.raises(OutputError, match="also an input"):
        check_outputs([tmp_path / "." / "in.csv"], inputs=[src])


def test_output_inside_an_input_folder_is_refused(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    bag.mkdir()
    with pytest.raises(OutputError, match="inside the input folder"):
        check_outputs([bag / "metadata.yaml"], inputs=[bag])


def test_two_outputs_that_are_one_file_are_refused(tmp_path: Path) -> None:
    o = tmp_path / "o.csv"
    with pytest.raises(OutputError, match="given twice"):
        check_outputs([o, tmp_path / "x" / ".." / "o.csv"], inputs=[])


def test_none_outputs_are_skipped_and_real_paths_returned(tmp_path: Path) -> None:
    real = tmp_path / "real.csv"
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    assert check_outputs([None, link]) == [real]


def test_missing_folder_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        check_outputs([tmp_path / "nope" / "o.csv"])


def test_folder_target_is_refused(tmp_path: Path) -> None:
    with pytest.raises(OutputError, match="folder"):
        check_outputs([tmp_path])


def test_fifo_target_is_refused_and_stays_a_fifo(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="FIFO"):
        check_outputs([fifo])
    with pytest.raises(OutputError, match="FIFO"), atomic_path(fifo) as tmp:
        tmp.write_text("x")
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_link_to_a_character_device_is_refused_and_the_device_kept(tmp_path: Path) -> None:
    link = tmp_path / "null"
    link.symlink_to(os.devnull)  # only read (stat), never written
    with pytest.raises(OutputError, match="device"):
        check_outputs([link])
    with pytest.raises(OutputError, match="device"), atomic_path(link) as tmp:
        tmp.write_text("x")
    assert link.is_symlink()
    assert stat.S_ISCHR(Path(os.devnull).stat().st_mode)


def test_read_only_target_is_refused_even_for_root(tmp_path: Path) -> None:
    t = tmp_path / "ro.csv"
    t.write_text("keep\n")
    t.chmod(0o444)
    with pytest.raises(OutputError, match="read-only"):
        check_outputs([t])
    with pytest.raises(OutputError, match="read-only"):
        _write(t, "new\n")
    assert t.read_text() == "keep\n"


def test_permissions_of_the_target_are_kept(tmp_path: Path) -> None:
    t = tmp_path / "secret.npz"
    t.write_text("old")
    t.chmod(0o600)
    _write(t, "new")
    assert t.read_text() == "new"
    assert stat.S_IMODE(t.stat().st_mode) == 0o600
    t.chmod(0o640)
    _write(t, "newer")
    assert stat.S_IMODE(t.stat().st_mode) == 0o640


def test_a_new_file_gets_the_umask_permissions(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        _write(tmp_path / "n.csv", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "n.csv").stat().st_mode) == 0o640


def test_a_symlink_has_its_target_written_and_stays_a_link(tmp_path: Path) -> None:
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    _write(link, "new")
    assert link.is_symlink()
    assert real.read_text() == "new"
    dangling = tmp_path / "dangling.csv"
    dangling.symlink_to(tmp_path / "data" / "later.csv")
    _write(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "data" / "later.csv").read_text() == "made"
    assert sorted(p.name for p in real.parent.iterdir()) == ["later.csv", "real.csv"]


def test_failure_inside_leaves_the_target_and_no_temporary(tmp_path: Path) -> None:
    t = tmp_path / "o.csv"
    t.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(t) as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert t.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["o.csv"]


def test_killed_writer_leaves_a_temporary_that_the_next_write_removes(tmp_path: Path) -> None:
    t = tmp_path / "big.npz"
    code = (
        "import os, sys\n"
        "from habsom._atomic import atomic_path\n"
        "with atomic_path(sys.argv[1]) as tmp:\n"
        "    tmp.write_bytes(b'x' * 1000)\n"
        "    os.kill(os.getpid(), 9)\n"
    )
    r = subprocess.run([sys.executable, "-c", code, str(t)], check=False)
    assert r.returncode == -9
    left = [p for p in tmp_path.iterdir() if p.name != "big.npz"]
    assert len(left) == 1 and "habsom-tmp" in left[0].name
    assert not t.exists()
    _write(t, "done")
    assert [p.name for p in tmp_path.iterdir()] == ["big.npz"]


def test_clean_stale_keeps_live_processes_and_foreign_files(tmp_path: Path) -> None:
    mine = _temp_name(tmp_path / "a.csv")
    mine.write_text("in progress")
    foreign = tmp_path / ".a.csv.99999999-0123abcd.tmp.csv"  # not our pattern
    foreign.write_text("someone else's")
    dead = _temp_name(tmp_path / "a.csv", pid=2147483647)
    dead.write_text("left by a killed run")
    assert clean_stale(tmp_path) == [dead]
    assert mine.exists() and foreign.exists()
