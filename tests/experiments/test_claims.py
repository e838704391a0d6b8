"""The claims on hand-made novelty arrays: each can pass and each can fail."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from habsom.experiments import claims as C
from habsom.experiments.protocol import EXPERIMENTS, NoveltyTrace, SeedResult

KINDS_A = {"crack": "crack", "door_1": "door"}
KINDS_ASTAR = {"crack": "crack", "door_1": "open_door"}
KINDS_B = {"door_1": "door"}


def trial(
    name: str,
    novelty: Sequence[float] | np.ndarray,
    labels: Sequence[tuple[str, ...]] | None = None,
    kinds: dict[str, str] | None = None,
    learn: bool = False,
) -> NoveltyTrace:
    nov = np.asarray(novelty, dtype=float)
    n = nov.size
    return NoveltyTrace(
        name,
        "X",
        learn,
        False,
        0.1 * np.arange(n, dtype=np.float64),
        nov,
        tuple(labels) if labels is not None else ((),) * n,
        kinds or {},
        np.zeros(n, dtype=np.int64),
    )


def door_labels(n: int, lo: int, hi: int, name: str = "door_1") -> list[tuple[str, ...]]:
    return [(name,) if lo <= i < hi else () for i in range(n)]


def with_door(base: float, door: float, n: int = 100, lo: int = 40, hi: int = 50) -> np.ndarray:
    v = np.full(n, base)
    v[lo:hi] = door
    return v


def seed_result(**over: tuple[NoveltyTrace, ...]) -> SeedResult:
    """A seed on which every claim holds; ``over`` replaces whole experiments."""
    n = 100
    lab = door_labels(n, 40, 50)
    decay = np.maximum(0.1, 1.0 - 0.09 * np.arange(n))  # quiet from scan 9 (0.9 m)
    exp1 = (
        trial("L1", decay, learn=True),
        trial("N1", np.full(n, 0.3)),
        trial("L2", np.full(n, 0.1), learn=True),
        trial("N2", np.full(n, 0.1)),
        trial("L3", np.full(n, 0.1), learn=True),
        trial("N3", np.full(n, 0.1)),
        trial("B", with_door(0.1, 0.6), lab, KINDS_B),
    )
    control = (trial("C1", np.full(n, 0.5), learn=True), trial("B", np.full(n, 0.7), lab, KINDS_B))
    e2a = (
        trial("N0", np.full(n, 0.1), lab, KINDS_A),
        trial("L1", with_door(0.1, 0.8), lab, KINDS_ASTAR, learn=True),
        trial("N1", with_door(0.1, 0.2), lab, KINDS_A),
        trial("L2", with_door(0.1, 0.5), lab, KINDS_ASTAR, learn=True),
        trial("N2", with_door(0.1, 0.4), lab, KINDS_A),
        trial("L3", with_door(0.1, 0.3), lab, KINDS_ASTAR, learn=True),
        trial("N3", with_door(0.1, 0.6), lab, KINDS_A),
    )
    e2b = (
        trial("N0", np.full(n, 0.1), lab, KINDS_A),
        trial("L1", np.full(n, 0.6), lab, KINDS_B, learn=True),
        trial("N1", with_door(0.1, 0.2), lab, KINDS_A),
        trial("L2", np.full(n, 0.4), lab, KINDS_B, learn=True),
        trial("N2", with_door(0.1, 0.3), lab, KINDS_A),
        trial("L3", np.full(n, 0.2), lab, KINDS_B, learn=True),
        trial("N3", with_door(0.1, 0.5), lab, KINDS_A),
    )
    exps = {"exp1": exp1, "control": control}
    for r in ("weights", "state"):
        exps[f"exp2a/{r}"] = e2a
        exps[f"exp2b/{r}"] = e2b
    exps.update({k.replace("__", "/"): v for k, v in over.items()})
    assert set(exps) == set(EXPERIMENTS)
    return SeedResult("test", 0, exps, np.zeros((2, 2, 3)), np.ones((2, 2)))


def by_id(results: list[C.ClaimResult]) -> dict[str, C.ClaimResult]:
    return {c.id: c for c in results}


def test_primitives() -> None:
    t = trial("N", [0.1, 0.5, 0.9, 0.15], [(), ("a",), ("a", "b"), ()])
    assert C.plain_mask(t).tolist() == [True, False, False, True]
    assert C.feature_mask(t, ["b"]).tolist() == [False, False, True, False]
    assert C.quiet_fraction(t.novelty) == 0.5
    mean, peak = C.response(t, ["a", "b"])
    assert mean == pytest.approx(0.7)
    assert peak == pytest.approx(0.9)  # both features peak at 0.9
    assert np.isnan(C.response(t, ["zzz"])[0])


def test_all_claims_pass_on_a_good_seed() -> None:
    res = by_id(C.evaluate([seed_result()]))
    assert list(res) == list(C.CLAIM_IDS)
    failed = [cid for cid, c in res.items() if not c.passed]
    assert failed == []
    assert res["e1-wall-fast"].measured["first_quiet_m"] == pytest.approx(0.9)
    assert res["e1-b-doors"].measured["ratio"] == pytest.approx(6.0)


def test_each_claim_can_fail() -> None:
    n = 100
    lab = door_labels(n, 40, 50)
    good = seed_result()
    e1 = list(good.experiments["exp1"])
    e1[5] = trial("N3", with_door(0.1, 0.5, lo=0, hi=15))  # 15% of N3 not quiet
    e1[0] = trial("L1", np.maximum(0.1, 1.0 - 0.02 * np.arange(n)), learn=True)  # quiet at 4.5 m
    e1[6] = trial("B", with_door(0.1, 0.15), lab, KINDS_B)  # doors 1.5x the wall
    e2a = list(good.experiments["exp2a/state"])
    e2a[5] = trial("L3", with_door(0.1, 0.9), lab, KINDS_ASTAR, learn=True)  # door rises
    e2a[6] = trial("N3", np.full(n, 0.25), lab, KINDS_A)  # wall loud
    e2b = list(good.experiments["exp2b/state"])
    e2b[5] = trial("L3", np.full(n, 0.58), lab, KINDS_B, learn=True)  # falls by only 0.02
    e2b[6] = trial("N3", with_door(0.1, 0.2), lab, KINDS_A)  # A's door flat
    bad = seed_result(
        exp1=tuple(e1),
        control=(trial("C1", np.full(n, 0.5)), trial("B", np.full(n, 0.15), lab, KINDS_B)),
        exp2a__state=tuple(e2a),
        exp2b__state=tuple(e2b),
    )
    res = by_id(C.evaluate([bad]))
    for cid in (
        "e1-learns-a",
        "e1-wall-fast",
        "e1-b-doors",
        "e1-control",
        "e2-door-learned:state",
        "e2-door-forgotten:state",
        "e2-b-learned:state",
        "e2-a-forgotten:state",
    ):
        assert not res[cid].passed, cid
        assert res[cid].fraction_of_seeds == 0.0
    # the other reading was left good
    assert res["e2-door-learned:weights"].passed
    assert res["fig1-recovery"].passed


def test_wall_never_quiet_is_infinite_and_fails() -> None:
    e1 = list(seed_result().experiments["exp1"])
    e1[0] = trial("L1", np.full(100, 0.5), learn=True)
    res = by_id(C.evaluate([seed_result(exp1=tuple(e1))]))
    assert res["e1-wall-fast"].measured["first_quiet_m"] == np.inf
    assert not res["e1-wall-fast"].passed


def test_median_and_fraction_over_seeds() -> None:
    good = seed_result()
    e1 = list(good.experiments["exp1"])
    e1[6] = trial("B", with_door(0.1, 0.15), door_labels(100, 40, 50), KINDS_B)
    bad = seed_result(exp1=tuple(e1))
    res = by_id(C.evaluate([good, good, bad]))["e1-b-doors"]
    assert res.passed  # the median ratio is the good seeds' 6
    assert res.fraction_of_seeds == pytest.approx(2 / 3)
    res = by_id(C.evaluate([good, bad, bad]))["e1-b-doors"]
    assert not res.passed
    assert res.fraction_of_seeds == pytest.approx(1 / 3)


def test_recovery_from_curve_matches_closed_form() -> None:
    from habsom.core.habituation import recovery_presentations

    assert C.recovery_from_curve() == recovery_presentations(tau=100.0) == 280
    assert C.recovery_from_curve(tau=1000.0) == recovery_presentations(tau=1000.0)


def test_evaluate_refuses_no_seeds() -> None:
    with pytest.raises(ValueError, match="no seeds"):
        C.evaluate([])
