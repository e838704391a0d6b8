"""State files version 2: model tags, the version-1 fixture, hostile files, unsaveable states."""

from __future__ import annotations

import importlib.util
import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from habsom import NoveltyFilter, StateFileError
from habsom.state import load_state

DATA = Path(__file__).parent / "data"


def npy_header(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": dtype, "fortran_order": False, "shape": shape}
    )
    return buf.getvalue()


def meta_npy(meta: dict[str, object]) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.frombuffer(json.dumps(meta).encode(), np.uint8))
    return buf.getvalue()


def test_version_1_fixture_loads_and_goes_on_as_before() -> None:
    """The fixture was written by the version-1 code; the same filter, rebuilt, must match."""
    g = NoveltyFilter.load(DATA / "state-v1.npz")
    ref = NoveltyFilter(5, 4, 3, seed=2, eta_neighbour=0.1, stimulus="distance", tau_winner=20.0)
    ref.process(np.random.default_rng(1).random((30, 5)))
    assert g.params == ref.params and g.n_learned == ref.n_learned == 30
    assert np.array_equal(g.weights, ref.weights) and np.array_equal(g.efficacy, ref.efficacy)
    Y = np.random.default_rng(2).random((20, 5))
    assert np.array_equal(g.process(Y), ref.process(Y))


def test_version_2_is_tagged_and_resumes_bit_for_bit(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    f = NoveltyFilter(4, 3, 3, seed=1, novelty="combined", scale_window=20, scale_refresh=7)
    f.process(rng.random((53, 4)))
    p = tmp_path / "f.npz"
    f.save(p)
    with zipfile.ZipFile(p) as zf:
        meta = json.loads(np.lib.format.read_array(zf.open("meta.npy")).tobytes())
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_STORED}
        assert sorted(zf.namelist()) == [
            "efficacy.npy",
            "meta.npy",
            "scale_ring.npy",
            "weights.npy",
        ]
    assert (meta["version"], meta["model"], meta["scale_count"]) == (2, "som", 53)
    g = load_state(p)
    assert isinstance(g, NoveltyFilter) and g.scale == f.scale
    X = rng.random((100, 4))
    assert np.array_equal(g.process(X), f.process(X))
    assert g.scale == f.scale


def write_zip(path: Path, members: dict[str, bytes], compress: int = zipfile.ZIP_STORED) -> None:
    with zipfile.ZipFile(path, "w", compression=compress) as zf:
        for name, data in members.items():
            zf.writestr(name, data)


def v2_meta(shape: list[int]) -> dict[str, object]:
    rows, cols, dim = shape
    return {
        "format": "habsom-state",
        "version": 2,
        "model": "som",
        "arrays": {
            "weights": {"dtype": "<f8", "shape": shape},
            "efficacy": {"dtype": "<f8", "shape": [rows, cols]},
        },
        "rows": rows,
        "cols": cols,
        "dim": dim,
        "n_learned": 0,
        "params": {"scale": 1.0},
    }


@pytest.mark.parametrize("version", [1, 2])
def test_a_tiny_file_declaring_an_enormous_shape_is_refused(tmp_path: Path, version: int) -> None:
    shape = [1 << 24, 1 << 24, 1 << 20]
    meta = v2_meta(shape) if version == 2 else {"format": "habsom-state", "version": 1}
    if version == 1:
        meta.update(rows=shape[0], cols=shape[1], dim=shape[2], n_learned=0, params={})
    p = tmp_path / "bomb.npz"
    write_zip(
        p,
        {
            "meta.npy": meta_npy(meta),
            "weights.npy": npy_header(tuple(shape)),
            "efficacy.npy": npy_header(tuple(shape[:2])),
        },
    )
    assert p.stat().st_size < 2000
    with pytest.raises(StateFileError, match=r"declares shape .* but its member holds"):
        NoveltyFilter.load(p)


def test_header_shape_must_match_the_metadata(tmp_path: Path) -> None:
    p = tmp_path / "f.npz"
    write_zip(
        p,
        {
            "meta.npy": meta_npy(v2_meta([2, 2, 3])),
            "weights.npy": npy_header((2, 3, 2)) + bytes(96),
            "efficacy.npy": npy_header((2, 2)) + bytes(32),
        },
    )
    with pytest.raises(StateFileError, match=r"weights has shape \(2, 3, 2\), metadata says"):
        NoveltyFilter.load(p)


def test_compressed_members_are_refused(tmp_path: Path) -> None:
    """A deflate bomb: a few kB that would inflate to 64 MB. Refused before any inflation."""
    p = tmp_path / "zip.npz"
    meta = v2_meta([1000, 1000, 50])
    with zipfile.ZipFile(p, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("meta.npy", meta_npy(meta))
        with zf.open("weights.npy", "w", force_zip64=True) as fh:
            fh.write(npy_header((1000, 1000, 50)))
            block = bytes(1 << 20)
            for _ in range(64):
                fh.write(block)
        zf.writestr("efficacy.npy", npy_header((1000, 1000)) + bytes(8_000_000))
    assert p.stat().st_size < 2_000_000
    with pytest.raises(StateFileError, match="compressed"):
        NoveltyFilter.load(p)
    # A real state written compressed is refused too.
    f = NoveltyFilter(3, 2, 2, seed=0)
    good = tmp_path / "good.npz"
    f.save(good)
    with zipfile.ZipFile(good) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    write_zip(p, members, zipfile.ZIP_DEFLATED)
    with pytest.raises(StateFileError, match=r"member .* is compressed"):
        NoveltyFilter.load(p)


def test_another_models_file(tmp_path: Path) -> None:
    p = tmp_path / "f.npz"
    meta = v2_meta([2, 2, 3])
    meta["model"] = "gwr"
    write_zip(
        p,
        {
            "meta.npy": meta_npy(meta),
            "weights.npy": npy_header((2, 2, 3)) + bytes(96),
            "efficacy.npy": npy_header((2, 2)) + bytes(32),
        },
    )
    with pytest.raises(StateFileError, match="holds a 'gwr' model, not a 'som' model"):
        NoveltyFilter.load(p)
    if importlib.util.find_spec("habsom.models.gwr") is None:
        with pytest.raises(StateFileError, match="model 'gwr' is not available"):
            load_state(p)
    meta["model"] = "hopfield"
    write_zip(p, {"meta.npy": meta_npy(meta)})
    with pytest.raises(StateFileError, match="expected members"):
        load_state(p)


def test_a_non_finite_state_is_never_saved(tmp_path: Path) -> None:
    p = tmp_path / "f.npz"
    f = NoveltyFilter(3, 2, 2, seed=0)
    f.save(p)
    before = p.read_bytes()
    bad = f.copy()
    bad._y[1] = np.nan  # a corrupted state, however it came about
    with pytest.raises(StateFileError, match=r"not saved.*efficacy holds NaN or infinite"):
        bad.save(p)
    assert p.read_bytes() == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["f.npz"]
