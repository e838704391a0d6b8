"""The rehearsal test: the unique-door corridors and the configuration that runs them."""

from __future__ import annotations

import tomllib
from functools import partial
from typing import Any

import numpy as np
import pytest

from habsom.experiments.evidence import closed_door_shared
from habsom.experiments.protocol import run_seed
from habsom.experiments.trials import ENVIRONMENTS
from habsom.experiments.variants import CORRIDOR_ABLATIONS, get
from tests.experiments.synthetic import source as synthetic

short = partial(synthetic, length_m=9.0)
PAIRS = [("A.toml", "A-unique.toml"), ("A_star.toml", "A_star-unique.toml")]


def _shipped(name: str) -> dict[str, Any]:
    from importlib import resources

    text = resources.files("habsom.sim.environments").joinpath(name).read_text("utf-8")
    return tomllib.loads(text)


def _door_2_parts(doc: dict[str, Any]) -> tuple[list[Any], list[Any], list[Any]]:
    feats = [f for f in doc["features"] if f["name"] == "door_2"]
    leaves = [w for w in doc["walls"] if w.get("feature") == "door_2"]
    return feats, leaves, [w["points"] for w in doc["walls"] if w["name"] == "corridor"]


@pytest.mark.parametrize(("shipped", "ablation"), PAIRS)
def test_ablation_corridors_differ_only_at_door_2(shipped: str, ablation: str) -> None:
    a, b = _shipped(shipped), tomllib.loads((ENVIRONMENTS / ablation).read_text("utf-8"))
    for key in ("robot", "start", "surfaces"):
        assert a[key] == b[key]
    assert [f["name"] for f in a["features"]] == [f["name"] for f in b["features"]]
    others = [f for f in a["features"] if f["name"] != "door_2"]
    assert others == [f for f in b["features"] if f["name"] != "door_2"]
    assert [w for w in a["walls"] if w.get("feature") != "door_2" and w["name"] != "corridor"] == [
        w for w in b["walls"] if w.get("feature") != "door_2" and w["name"] != "corridor"
    ]
    (fa,), _, (pa,) = _door_2_parts(a)
    (fb,), leaves, (pb,) = _door_2_parts(b)
    assert fa["kind"] == fb["kind"]
    # the corridor wall: only door_2's far jamb moves, from x = 7.90 to 8.80 (1.80 m wide),
    # the same change in both files
    assert len(pa) == len(pb)
    moved = [(p, q) for p, q in zip(pa, pb, strict=True) if p != q]
    assert [p[0] for p, _ in moved] == [7.90, 7.90] and [q[0] for _, q in moved] == [8.80, 8.80]
    assert [p[1] for p, _ in moved] == [q[1] for _, q in moved]
    x0, y0, x1, y1 = fb["extent"]
    assert all(x0 <= q[0] <= x1 and y0 <= q[1] <= y1 for _, q in moved)
    if shipped == "A_star.toml":
        assert len(leaves) == 2  # a double door: both leaves swung in


def test_ablation_corridors_load_with_the_shipped_features() -> None:
    pytest.importorskip("habsom.sim")
    from habsom.sim import load_environment

    for shipped, ablation in (("A", "A-unique"), ("A*", "A_star-unique")):
        e = load_environment(ENVIRONMENTS / f"{ablation}.toml")
        assert e.features == load_environment(shipped).features


def test_unique_door_configuration_runs_and_swaps_only_a_and_a_star() -> None:
    assert set(CORRIDOR_ABLATIONS) == {"unique-door", "per-metre+unique-door"}
    v = get("per-metre+unique-door")
    assert v.params["tau_recover"] == 1000.0 and v.environments["A*"] == "A_star-unique"
    paper, unique = run_seed(0, short, [get("paper"), get("unique-door")], n_learning=2)
    assert [t.env for t in unique.experiments["exp2a/state"]] == ["A", "A*", "A", "A*", "A"]
    # same seeds: B and the control area are the very same passes, A's differ (door_2)
    for key in ("control",):
        for s, u in zip(paper.experiments[key], unique.experiments[key], strict=True):
            np.testing.assert_array_equal(s.novelty, u.novelty)
    assert not np.array_equal(paper.trial("exp1", "N1").novelty, unique.trial("exp1", "N1").novelty)
    # in the synthetic corridor door_2 is its own pattern: learning in A* cannot rehearse it
    assert closed_door_shared(paper) == 1.0
    assert closed_door_shared(unique) < closed_door_shared(paper)
    assert closed_door_shared(unique, reach=1) >= closed_door_shared(unique)


def test_unique_door_on_the_simulator() -> None:
    pytest.importorskip("habsom.sim")
    from habsom.experiments.trials import sim_source

    (r,) = run_seed(0, sim_source, [get("unique-door")], n_learning=1, rows=6, cols=6)
    n1 = r.trial("exp1", "N1")
    assert n1.env == "A" and n1.novelty.shape == (100,)
    # the double door: door_2 is seen over more of the route than the single door_1
    seen = {d: sum(d in lab for lab in n1.labels) for d in ("door_1", "door_2")}
    assert seen["door_2"] > seen["door_1"]
