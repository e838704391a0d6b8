"""Seeded mutations of real files (the repository's bag, a state file, a CSV log, a TOML
environment): every reader answers with a correct result or a one-line error, never a
traceback; the input is never changed and nothing is left beside it.

Mutations: flipped bytes, a truncation, a deleted or an inserted run of bytes, a
duplicated block, a field overwritten with a huge number. Each case is seeded (the seed is
in the test id), so a failure reproduces exactly.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom.cli.app import app
from habsom.errors import HabsomError
from habsom.sim.errors import EnvironmentFileError

BAG = Path(__file__).parents[2] / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
#: The errors a reader may raise on purpose; anything else is a bug.
EXPECTED = (HabsomError, EnvironmentFileError)
runner = CliRunner()


def mutate(data: bytes, seed: int) -> bytes:
    """One seeded mutation of ``data`` (never the identity)."""
    rng = np.random.default_rng(seed)
    b = bytearray(data)
    n = len(b)
    kind = seed % 6
    if kind == 0:  # flip a few bytes
        for k in rng.integers(0, n, size=int(rng.integers(1, 8))):
            b[int(k)] ^= int(rng.integers(1, 256))
    elif kind == 1:  # truncate
        del b[int(rng.integers(0, n)) :]
    elif kind == 2:  # delete a run
        k = int(rng.integers(0, n))
        del b[k : k + int(rng.integers(1, 64))]
    elif kind == 3:  # insert random bytes
        k = int(rng.integers(0, n))
        b[k:k] = rng.integers(0, 256, size=int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
    elif kind == 4:  # duplicate a block
        k = int(rng.integers(0, n))
        b[k:k] = b[k : k + int(rng.integers(1, 512))]
    else:  # a huge number where a digit or a length was
        k = int(rng.integers(0, max(n - 8, 1)))
        b[k : k + 4] = b"\xff\xff\xff\x7f" if rng.random() < 0.5 else b"9e99"
    out = bytes(b)
    return out if out != data else data + b"\0"


def _csv_text() -> bytes:
    rng = np.random.default_rng(0)
    rows = rng.uniform(0.2, 3.8, size=(25, 16))
    head = "time_s," + ",".join(f"range_{j}" for j in range(16))
    body = [f"{0.1 * i:.1f}," + ",".join(f"{v:.3f}" for v in r) for i, r in enumerate(rows)]
    return ("\n".join([head, *body]) + "\n").encode()


def _state_bytes(folder: Path) -> bytes:
    f = NoveltyFilter(16, seed=0)
    f.process(np.random.default_rng(1).uniform(0, 1, size=(20, 16)))
    f.save(folder / "seed-state.npz")
    data = (folder / "seed-state.npz").read_bytes()
    (folder / "seed-state.npz").unlink()
    return data


def _toml_bytes() -> bytes:
    return resources.files("habsom.sim.environments").joinpath("A.toml").read_bytes()


def _read_log(p: Path) -> Any:
    from habsom.io import read_log

    log = read_log(p)
    assert log.values.ndim == 2 and len(log.values) > 0
    return log


def _load_state(p: Path) -> Any:
    f = NoveltyFilter.load(p)
    assert np.isfinite(f.weights).all() and np.isfinite(f.efficacy).all()
    return f


def _load_env(p: Path) -> Any:
    from habsom.sim.environment import load_environment

    return load_environment(p)


CASES: dict[str, tuple[str, Callable[[Path], Any]]] = {
    "bag": ("run.bag", _read_log),
    "csv": ("log.csv", _read_log),
    "state": ("state.npz", _load_state),
    "toml": ("env.toml", _load_env),
}
SEEDS = {"bag": range(8), "csv": range(24), "state": range(24), "toml": range(24)}


def _original(kind: str, folder: Path) -> bytes:
    if kind == "bag":
        return BAG.read_bytes()
    if kind == "csv":
        return _csv_text()
    if kind == "state":
        return _state_bytes(folder)
    return _toml_bytes()


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize(("kind", "seed"), [(k, s) for k, seeds in SEEDS.items() for s in seeds])
def test_a_mutated_file_is_read_or_refused_in_one_line(
    tmp_path: Path, kind: str, seed: int
) -> None:
    name, read = CASES[kind]
    p = tmp_path / name
    p.write_bytes(mutate(_original(kind, tmp_path), seed))
    before = _digest(p)
    try:
        read(p)
    except EXPECTED as exc:
        msg = str(exc)
        assert msg and "\n" not in msg, f"not one line: {msg!r}"
    assert _digest(p) == before
    assert [q.name for q in tmp_path.iterdir()] == [name]


@pytest.mark.parametrize("seed", range(6))
def test_habsom_score_on_a_mutated_log_exits_cleanly(tmp_path: Path, seed: int) -> None:
    """Through the command: exit 0 with a whole output, or exit 2, one error line, no output."""
    src = tmp_path / ("run.bag" if seed % 2 else "log.csv")
    if seed % 2:
        shutil.copy(BAG, src)
        src.write_bytes(mutate(src.read_bytes(), seed))
    else:
        src.write_bytes(mutate(_csv_text(), seed))
    before = _digest(src)
    out = tmp_path / "n.csv"
    r = runner.invoke(app, ["score", str(src), "--out", str(out), "--ranges"])
    assert "Traceback" not in r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    assert _digest(src) == before
    if r.exit_code == 0:
        assert out.read_text().startswith(("time_s,", "novelty,"))
        assert sorted(q.name for q in tmp_path.iterdir()) == sorted([src.name, "n.csv"])
    else:
        assert r.exit_code == 2, r.output
        errors = [line for line in r.output.splitlines() if line.startswith("error:")]
        assert len(errors) == 1, r.output
        assert [q.name for q in tmp_path.iterdir()] == [src.name]
