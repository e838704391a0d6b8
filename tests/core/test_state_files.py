"""The SOM's state files: what a round trip keeps, its metadata and arrays checked, atomic
writes. Truncated, random, flipped and pickled files, and missing or extra members, are
refused for every model by the conformance suite (``tests/models/conformance.py``)."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from habsom import NoveltyFilter, StateFileError


@pytest.fixture
def saved(tmp_path: Path) -> Path:
    f = NoveltyFilter(5, 4, 3, seed=2, eta_neighbour=0.1, stimulus="distance", tau_winner=20.0)
    f.process(np.random.default_rng(1).random((30, 5)))
    p = tmp_path / "f.npz"
    f.save(p)
    return p


def members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


def write_members(path: Path, m: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w") as zf:
        for n, b in m.items():
            zf.writestr(n, b)


def npy(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, a, allow_pickle=True)
    return buf.getvalue()


def meta_of(path: Path) -> dict[str, object]:
    raw = np.lib.format.read_array(io.BytesIO(members(path)["meta.npy"]))
    out: dict[str, object] = json.loads(raw.tobytes())
    return out


def test_round_trip_keeps_everything(saved: Path) -> None:
    g = NoveltyFilter.load(saved)
    assert g.params.eta_neighbour == 0.1 and g.params.stimulus == "distance"
    assert (g.rows, g.cols, g.dim, g.n_learned) == (4, 3, 5, 30)
    assert meta_of(saved)["format"] == "habsom-state"


def expect_refused(path: Path, match: str) -> None:
    with pytest.raises(StateFileError, match=match) as info:
        NoveltyFilter.load(path)
    assert str(path) in str(info.value)


def test_missing_and_empty(tmp_path: Path) -> None:
    expect_refused(tmp_path / "nope.npz", "no such file")
    (tmp_path / "empty.npz").write_bytes(b"")
    expect_refused(tmp_path / "empty.npz", "empty")


def test_wrong_version_and_format(saved: Path, tmp_path: Path) -> None:
    m = members(saved)
    for key, value, match in [
        ("version", 99, "unsupported habsom-state version 99"),
        ("format", "other", "not a habsom-state file"),
        ("rows", -3, "rows"),
        ("n_learned", -1, "n_learned"),
    ]:
        meta = meta_of(saved)
        meta[key] = value
        m2 = dict(m, **{"meta.npy": npy(np.frombuffer(json.dumps(meta).encode(), np.uint8))})
        bad = tmp_path / f"{key}.npz"
        write_members(bad, m2)
        expect_refused(bad, match)


def test_bad_params_refused(saved: Path, tmp_path: Path) -> None:
    meta = meta_of(saved)
    meta["params"] = {**meta["params"], "tau_winner": 0.1}  # type: ignore[dict-item]
    m = dict(
        members(saved), **{"meta.npy": npy(np.frombuffer(json.dumps(meta).encode(), np.uint8))}
    )
    bad = tmp_path / "params.npz"
    write_members(bad, m)
    expect_refused(bad, "invalid parameters.*tau_winner")


def test_oversized_and_extra_members(saved: Path, tmp_path: Path) -> None:
    m = members(saved)
    big = dict(m, **{"weights.npy": npy(np.zeros((400, 3, 5)))})
    bad = tmp_path / "big.npz"
    write_members(bad, big)
    expect_refused(bad, "larger than its declared shape")
    write_members(bad, dict(m, **{"extra.npy": b"x"}))
    expect_refused(bad, "expected members")
    wrong = dict(m, **{"efficacy.npy": npy(np.zeros((4, 3), dtype=np.float32))})
    write_members(bad, wrong)
    expect_refused(bad, "dtype float32")
    nan = dict(m, **{"efficacy.npy": npy(np.full((4, 3), np.nan))})
    write_members(bad, nan)
    expect_refused(bad, "NaN")


def test_failed_write_keeps_old_file(saved: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    before = saved.read_bytes()

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(OSError, match="disk full"):
        NoveltyFilter(5, seed=0).save(saved)
    assert saved.read_bytes() == before
    assert sorted(p.name for p in saved.parent.iterdir()) == ["f.npz"]  # no temporary left


def test_save_into_missing_folder_names_the_target(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "f.npz"
    with pytest.raises(
        FileNotFoundError, match=r"cannot write .*f\.npz: the folder .* does not exist"
    ):
        NoveltyFilter(3, seed=0).save(target)
    assert not (tmp_path / "no").exists()
