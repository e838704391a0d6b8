"""Inputs that used to crash or run away: each is a one-line error naming the limit."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import InputError
from habsom.io.mcap_out import write_mcap
from habsom.pipeline import MAX_RING, ScoreConfig
from habsom.sim.environment import MAX_DEPTH, MAX_VERTICES, load_environment, parse_environment
from habsom.sim.errors import EnvironmentFileError

runner = CliRunner()
A_TOML = resources.files("habsom.sim.environments").joinpath("A.toml").read_text("utf-8")


def _fails(args: list[str], match: str) -> None:
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert match in " ".join(r.output.split()), r.output


def _csv(path: Path, times: list[float]) -> Path:
    """A log of 16 ranges a scan (the input length the other tests compile) at ``times``."""
    rows = [f"{t!r}," + ",".join(["1.0", "2.0"] * 8) for t in times]
    header = "time_s," + ",".join(f"range_{j}" for j in range(16))
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def test_mcap_of_negative_times_is_refused_in_one_line(tmp_path: Path) -> None:
    src = _csv(tmp_path / "neg.csv", [-5.0, -4.9, -4.8])
    _fails(
        ["score", str(src), "--out", str(tmp_path / "n.mcap")], "MCAP times are nanoseconds from 0"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["neg.csv"]
    with pytest.raises(InputError, match="start at -5 s"):
        write_mcap(tmp_path / "x.mcap", np.array([-5 * 10**9]), np.array([1.0]))


def test_mcap_of_huge_times_is_refused_on_reading(tmp_path: Path) -> None:
    src = _csv(tmp_path / "huge.csv", [1e10, 1e10 + 0.1])
    _fails(["score", str(src), "--out", str(tmp_path / "n.mcap")], "is not a time in seconds")


def test_mcap_at_the_largest_time_is_written(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    t = np.array([0, 2**63 - 1], dtype=np.int64)
    write_mcap(tmp_path / "x.mcap", t, np.array([1.0, 0.5]))
    with (tmp_path / "x.mcap").open("rb") as fh:
        times = [m.log_time for _s, _c, m in make_reader(fh).iter_messages()]
    assert times == [0, 2**63 - 1]


def test_a_huge_ring_is_refused_before_any_allocation(tmp_path: Path) -> None:
    src = _csv(tmp_path / "a.csv", [0.0, 0.1])
    _fails(
        ["score", str(src), "--out", str(tmp_path / "n.csv"), "--ring", "100000000"],
        "--ring 100000000: resample onto 1 to 4096",
    )
    with pytest.raises(ValueError, match="resample onto"):
        ScoreConfig(ring=MAX_RING + 1)
    assert ScoreConfig(ring=MAX_RING).ring == MAX_RING


def test_deeply_nested_toml_is_refused_with_the_depth_limit(tmp_path: Path) -> None:
    deep = tmp_path / "deep.toml"
    deep.write_text("name = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(EnvironmentFileError, match=f"nested deeper than {MAX_DEPTH} levels"):
        load_environment(deep)
    _fails(["sim", "trial", str(deep), "--out", str(tmp_path / "t.csv")], "nested deeper than")
    # brackets inside strings and comments do not count; the shipped files pass
    text = A_TOML.replace('name = "A"', 'name = "' + "[" * 100 + '"  # ' + "{" * 100)
    assert parse_environment(text).name == "[" * 100


def test_a_wall_of_too_many_vertices_is_refused_before_any_ray_is_cast(tmp_path: Path) -> None:
    n = MAX_VERTICES + 1
    pts = ", ".join(f"[{i * 1e-3:.3f}, {-3 - 0.01 * (i % 2):.2f}]" for i in range(n))
    k = A_TOML.index("[[walls]]")
    wall = f'[[walls]]\nsurface = "breezeblock"\nheight_m = 2.5\npoints = [{pts}]\n\n'
    env = tmp_path / "zig.toml"
    env.write_text(A_TOML[:k] + wall + A_TOML[k:])
    with pytest.raises(EnvironmentFileError, match=f"over the limit of {MAX_VERTICES}"):
        load_environment(env)


def test_an_environment_file_over_the_size_limit_is_refused_unread(tmp_path: Path) -> None:
    big = tmp_path / "big.toml"
    with big.open("wb") as fh:
        fh.truncate(9 * 2**20)
    with pytest.raises(EnvironmentFileError, match="over the limit of 8 MiB"):
        load_environment(big)
