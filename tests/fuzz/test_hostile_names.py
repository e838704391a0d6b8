"""Output names at and past the limit on a name's length, and files that look like the
output policy's temporaries: a legal name is written (its temporary within 255 bytes), a name
past the limit is refused in one line, and stale-temporary cleanup removes only what a
habsom run of this user left (the name's seal right, a regular file, its process gone)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom._atomic import OutputError, _temp_name, atomic_path, check_target, clean_stale
from habsom.cli.app import app

runner = CliRunner()
DEAD = 2147483647  # a pid no process has

#: Two scans of 16 ranges (the input length the other tests compile).
LOG = (
    "\n".join(
        ["time_s," + ",".join(f"range_{j}" for j in range(16))]
        + [
            f"{0.1 * i:.1f}," + ",".join([f"{1.0 + 0.5 * i}", f"{2.0 + 0.5 * i}"] * 8)
            for i in range(2)
        ]
    )
    + "\n"
)


def test_a_246_character_output_name_is_written(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    log.write_text(LOG)
    out = tmp_path / ("b" * 242 + ".csv")
    r = runner.invoke(app, ["score", str(log), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert out.read_text().startswith("time_s")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([log.name, out.name])


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    stem=st.text(
        st.characters(blacklist_categories=["Cs"], blacklist_characters="/\0"),
        min_size=1,
        max_size=255,
    ),
    suffix=st.sampled_from(["", ".csv", ".npz", ".png", "." + "x" * 40]),
)
def test_every_legal_name_gets_a_temporary_within_the_limit(
    tmp_path: Path, stem: str, suffix: str
) -> None:
    name = stem + suffix
    if len(os.fsencode(name)) > 255 or name in (".", ".."):
        return
    tmp = _temp_name(tmp_path / name)
    assert tmp.parent == tmp_path and len(os.fsencode(tmp.name)) <= 255
    real = Path(name).suffix  # the name's own: "0.0" ends in ".0" whatever was added
    if len(os.fsencode(real)) <= 32:
        assert tmp.name.endswith(f".habsom-tmp{real}")  # a writer may read the suffix


def test_a_name_past_the_limit_is_refused_in_one_line(tmp_path: Path) -> None:
    long = tmp_path / ("a" * 300 + ".csv")
    with pytest.raises(OutputError, match=r"its name is 304 bytes, over the 255 bytes"):
        check_target(long)
    with pytest.raises(OutputError, match="304 bytes"), atomic_path(long) as tmp:
        tmp.write_text("never")
    r = runner.invoke(app, ["sim", "trial", "A", "--out", str(long)])
    assert r.exit_code == 2 and "over the 255 bytes" in r.output and "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []


def test_cleanup_removes_only_what_a_dead_habsom_run_left(tmp_path: Path) -> None:
    target = tmp_path / "a.csv"
    stale = _temp_name(target, pid=DEAD)
    stale.write_text("left by a killed run")
    running = _temp_name(target)  # this process's: in progress
    running.write_text("in progress")
    unsealed = tmp_path / f".a.csv.{DEAD}-0123abcd-00000000.habsom-tmp.csv"
    unsealed.write_text("a user's file that looks like a temporary")
    old_style = tmp_path / f".a.csv.{DEAD}-0123abcd.habsom-tmp.csv"
    old_style.write_text("looks like one, without a seal")
    folder = _temp_name(target, pid=DEAD)
    folder.mkdir()
    link = _temp_name(target, pid=DEAD)
    link.symlink_to(target)
    assert clean_stale(tmp_path) == [stale]
    assert running.exists() and unsealed.exists() and old_style.exists()
    assert folder.is_dir() and link.is_symlink()


def test_a_long_name_is_hashed_in_its_temporary_and_cleaned_alike(tmp_path: Path) -> None:
    target = tmp_path / ("é" * 120 + ".npz")  # 244 bytes
    stale = _temp_name(target, pid=DEAD)
    assert "é" not in stale.name and stale.name.endswith(".habsom-tmp.npz")
    stale.write_bytes(b"half")
    with atomic_path(target) as tmp:
        assert len(os.fsencode(tmp.name)) <= 255
        tmp.write_bytes(b"whole")
    assert target.read_bytes() == b"whole"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


def test_score_refuses_an_out_name_past_the_limit_in_one_line(tmp_path: Path) -> None:
    from habsom.datasets import dataset_path

    log = str(dataset_path("uci-24"))
    out = tmp_path / ("n" * 300 + ".csv")
    r = runner.invoke(app, ["score", log, "--out", str(out)])
    assert r.exit_code == 2, r.output
    assert "its name is 304 bytes, over the 255 bytes" in r.output
    assert "Traceback" not in r.output and "Errno" not in r.output
