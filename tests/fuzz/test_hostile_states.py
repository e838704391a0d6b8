"""Hostile state files whose metadata asks for large allocations or out-of-range values:
each is refused with a one-line :class:`~habsom.StateFileError` naming the problem, and a file
under 1 MB allocates at most 64 MB while it is refused (measured with ``tracemalloc``, which
numpy reports its arrays to). The constructors refuse a capacity beyond memory as clearly.
"""

from __future__ import annotations

import io
import json
import tracemalloc
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from habsom import NoveltyFilter, StateFileError
from habsom.core import memory
from habsom.errors import CapacityError, HabsomError
from habsom.models.gwr import GrowingNoveltyFilter
from habsom.state import load_state

#: What refusing a hostile file may allocate at most.
PEAK = 64 << 20
#: A budget for the cases that would fit this machine but not a small one.
SMALL = 256 << 20

Meta = dict[str, Any]
Arrays = dict[str, np.ndarray]
Edit = Callable[[Meta, Arrays], None]


@pytest.fixture(scope="module")
def som_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    f = NoveltyFilter(4, 3, 3, seed=0)
    f.process(np.random.default_rng(0).random((40, 4)))
    p = tmp_path_factory.mktemp("som") / "som.npz"
    f.save(p)
    return p


@pytest.fixture(scope="module")
def gwr_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    g = GrowingNoveltyFilter(4, seed=0)
    g.process(np.random.default_rng(0).random((40, 4)))
    p = tmp_path_factory.mktemp("gwr") / "gwr.npz"
    g.save(p)
    return p


def _read(path: Path) -> tuple[Meta, Arrays]:
    with zipfile.ZipFile(path) as zf:
        found = {n[:-4]: np.load(io.BytesIO(zf.read(n))) for n in zf.namelist()}
    meta = json.loads(found.pop("meta").tobytes())
    return meta, found


def _write(path: Path, meta: Meta, arrays: Arrays) -> Path:
    """A state file with this metadata (its array declarations made to fit) and arrays."""
    meta = {
        **meta,
        "arrays": {k: {"dtype": a.dtype.str, "shape": list(a.shape)} for k, a in arrays.items()},
    }
    raw = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    with path.open("wb") as fh:
        members: dict[str, Any] = {"meta": raw, **arrays}
        np.savez(fh, **members)
    assert path.stat().st_size < 1 << 20
    return path


def _hostile(source: Path, out: Path, edit: Edit) -> Path:
    meta, arrays = _read(source)
    edit(meta, arrays)
    return _write(out, meta, arrays)


def _refused_within(path: Path, match: str) -> int:
    """Load ``path``, expecting a refusal matching ``match``; the peak bytes allocated."""
    tracemalloc.start()
    try:
        with pytest.raises(StateFileError, match=match) as info:
            load_state(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert "\n" not in str(info.value)
    assert peak < PEAK, f"{peak / 2**20:.1f} MiB allocated while refusing {path.name}"
    return peak


@pytest.fixture
def small_budget(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    monkeypatch.setattr(memory, "memory_budget", lambda: SMALL)
    yield


def _params(**changes: Any) -> Edit:
    def edit(meta: Meta, arrays: Arrays) -> None:
        meta["params"].update(changes)

    return edit


def _array(key: str, value: Any) -> Edit:
    def edit(meta: Meta, arrays: Arrays) -> None:
        arrays[key] = np.full_like(arrays[key], value)

    return edit


GWR_CASES: dict[str, tuple[Edit, str]] = {
    "max_nodes=2**24": (_params(max_nodes=2**24), r"max_nodes=16777216, dim=4 needs 2 PiB"),
    "dim=2**20": (lambda m, a: m.update(dim=2**20), r"weights must be .* shape \(\d+, 1048576\)"),
    "efficacy=7": (_array("efficacy", 7.0), r"efficacy outside \[0.047619, 1\]"),
    "efficacy=-5": (_array("efficacy", -5.0), r"efficacy outside"),
    "y0=1e300": (_params(y0=1e300), r"y0=1e\+300 must be at most 1e\+150"),
    "alpha=1e-300": (_params(alpha=1e-300, tau_winner=1.0, tau_neighbour=1.0, tau_recover=1.0),
                     r"alpha=1e-300 is so small"),
    "y0=1e20": (_params(y0=1e20), r"y0 - 1/alpha rounds to y0"),
    "scale_window=10**7": (_params(scale_window=10**7), r"scale_ring must be float64"),
}  # fmt: skip


@pytest.mark.parametrize("case", GWR_CASES)
def test_a_hostile_gwr_state_is_refused_within_64_mb(
    gwr_file: Path, tmp_path: Path, case: str
) -> None:
    edit, match = GWR_CASES[case]
    _refused_within(_hostile(gwr_file, tmp_path / "bad.npz", edit), match)


def test_a_capacity_beyond_the_budget_is_refused_before_allocating(
    gwr_file: Path, tmp_path: Path, small_budget: None
) -> None:
    """``max_nodes=20000`` asks for 3.2 GB of edge ages: refused where that is beyond memory."""
    bad = _hostile(gwr_file, tmp_path / "bad.npz", _params(max_nodes=20000))
    _refused_within(bad, r"max_nodes=20000, dim=4 needs 2.98 GiB of memory; this machine")


def test_a_state_refused_after_its_capacity_fits_allocates_nothing_large(
    gwr_file: Path, tmp_path: Path
) -> None:
    """A network of 2000 slots (32 MB of edge ages) with a bad edge: refused before its
    arrays are allocated, not after."""

    def edit(meta: Meta, arrays: Arrays) -> None:
        meta["params"]["max_nodes"] = 2000
        arrays["edges"] = np.array([[0, 1999, 1]], dtype=np.int64)

    peak = _refused_within(_hostile(gwr_file, tmp_path / "bad.npz", edit), "live nodes")
    assert peak < 4 << 20


def _legacy_window(meta: Meta, arrays: Arrays) -> None:
    """A file from before match-aware readouts (no ring) with a large window: the ring it
    would get is not allocated before the bad efficacy is found."""
    meta["params"]["scale_window"] = 10**7
    meta.pop("scale_count")
    arrays.pop("scale_ring")
    arrays["efficacy"] = arrays["efficacy"] + 5


SOM_CASES: dict[str, tuple[Edit, str]] = {
    "efficacy=7": (_array("efficacy", 7.0), r"efficacy outside \[0.047619, 1\]"),
    "efficacy=-5": (_array("efficacy", -5.0), r"efficacy outside \[0.047619, 1\]"),
    "y0=1e300": (_params(y0=1e300), r"y0=1e\+300 must be at most 1e\+150"),
    "y0=0.01": (_params(y0=0.01), r"efficacy outside \[-0.942381, 0.01\]"),
    "alpha=2": (_params(alpha=2.0), r"efficacy outside"),
    "eta=7": (_params(eta=7.0), r"eta=7.0 must lie in \[0, 1\]"),
    "scale_window=10**7, legacy": (_legacy_window, r"efficacy outside"),
    "scale=-1": (lambda m, a: m.update(scale=-1.0, scale_count=3), r"scale=-1.0 must be a distance"),
    "rows=2**30": (lambda m, a: m.update(rows=2**30), r"rows=1073741824 must lie in \[1, 2\*\*24\]"),
}  # fmt: skip


@pytest.mark.parametrize("case", SOM_CASES)
def test_a_hostile_som_state_is_refused_within_64_mb(
    som_file: Path, tmp_path: Path, case: str
) -> None:
    edit, match = SOM_CASES[case]
    _refused_within(_hostile(som_file, tmp_path / "bad.npz", edit), match)


def test_a_distance_stimulus_state_may_habituate_below_the_unit_floor(
    tmp_path: Path,
) -> None:
    """With the distance stimulus an efficacy goes below ``y0 - 1/alpha``; it still loads."""
    f = NoveltyFilter(4, 2, 2, seed=0, stimulus="distance")
    f.process(np.random.default_rng(0).uniform(0, 30, size=(30, 4)))
    assert f.efficacy.min() < f.params.y0 - 1 / f.params.alpha
    f.save(tmp_path / "d.npz")
    assert np.array_equal(load_state(tmp_path / "d.npz").efficacy, f.efficacy)  # type: ignore[attr-defined]


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    model=st.sampled_from(["som", "gwr"]),
    key=st.sampled_from(["max_nodes", "calibration_window", "scale_window", "dim", "rows"]),
    value=st.one_of(
        st.integers(-3, 2**64), st.floats(allow_nan=True), st.sampled_from([2**24, 10**7])
    ),
)
def test_any_size_in_the_metadata_is_loaded_or_refused_within_64_mb(
    som_file: Path, gwr_file: Path, tmp_path: Path, model: str, key: str, value: Any
) -> None:
    """Whatever number a file puts where a size goes: a model within the budget, or a
    one-line refusal that allocated at most 64 MB."""
    source = som_file if model == "som" else gwr_file

    def edit(meta: Meta, arrays: Arrays) -> None:
        (meta if key in ("dim", "rows") else meta["params"])[key] = value

    bad = _hostile(source, tmp_path / "bad.npz", edit)
    tracemalloc.start()
    try:
        try:
            load_state(bad)
        except StateFileError as exc:
            assert "\n" not in str(exc)
            assert tracemalloc.get_traced_memory()[1] < PEAK
    finally:
        tracemalloc.stop()


def test_constructors_refuse_a_capacity_beyond_memory() -> None:
    with pytest.raises(CapacityError, match=r"max_nodes=16777216, dim=4 needs 2 PiB") as info:
        GrowingNoveltyFilter(4, max_nodes=2**24)
    assert isinstance(info.value, HabsomError) and not isinstance(info.value, MemoryError)
    with pytest.raises(CapacityError, match=r"a map of 4096 x 4096 units, dim=1048576 needs"):
        NoveltyFilter(2**20, 2**12, 2**12)


def test_constructors_refuse_what_a_smaller_machine_cannot_hold(small_budget: None) -> None:
    tracemalloc.start()
    try:
        with pytest.raises(CapacityError, match="max_nodes=20000"):
            GrowingNoveltyFilter(4, max_nodes=20000)
        with pytest.raises(CapacityError, match="a map of 100 x 100 units, dim=4000"):
            NoveltyFilter(4000, 100, 100)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1 << 20
    assert GrowingNoveltyFilter(4, max_nodes=1000).n_nodes == 2  # what fits is made


def test_with_params_refuses_habituation_that_leaves_the_efficacies_outside() -> None:
    f = NoveltyFilter(4, 2, 2, seed=0)
    f.process(np.random.default_rng(0).random((20, 4)))
    with pytest.raises(HabsomError, match=r"efficacy outside \[-0.942381, 0.01\]"):
        f.with_params(y0=0.01)
    assert f.with_params(radius=0).params.radius == 0


def test_memory_budget_is_at_most_what_the_system_reports(monkeypatch: pytest.MonkeyPatch) -> None:
    budget = memory.memory_budget()
    assert budget >= 4096
    monkeypatch.setattr(memory, "_cgroup_room", lambda: 1 << 20)
    assert memory.memory_budget() == min(budget, 1 << 20)
