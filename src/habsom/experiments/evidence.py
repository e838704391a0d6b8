"""Measurements behind the reference study's two findings, per seed.

1. With ``eta`` the same for the winner and its neighbours, neighbours become copies of the
   winner: :func:`neighbour_ratio` (mean weight distance between grid neighbours over the mean
   distance between all pairs of units; 1 for an unordered map, near 0 for copies) and
   :func:`wall_units` (distinct units winning the plain wall of a trial).
2. With recovery at ``tau_recover = 100`` per presentation a unit that wins only a few times
   per trial forgets between passes: :func:`first_encounter` (the novelty of the first scan
   of a feature in each learning trial: if it stays high, what was learned was forgotten
   before the next pass) and :func:`wins_per_unit` (how often a winning unit wins per trial).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from habsom.experiments.claims import feature_mask, names_of_kind, plain_mask
from habsom.experiments.protocol import NoveltyTrace, SeedResult

__all__ = [
    "EVIDENCE",
    "closed_door_shared",
    "first_encounter",
    "measure",
    "neighbour_ratio",
    "rehearsed",
    "rise_by_rehearsal",
    "wall_units",
    "wins_per_unit",
]


def neighbour_ratio(weights: NDArray[np.float64]) -> float:
    """Mean distance between 8-connected grid neighbours / mean distance over all unit pairs."""
    rows, cols, dim = weights.shape
    flat = weights.reshape(rows * cols, dim)
    diff = flat[:, None, :] - flat[None, :, :]
    dist = np.sqrt((diff * diff).sum(-1))
    r, c = np.divmod(np.arange(rows * cols), cols)
    cheb = np.maximum(abs(r[:, None] - r[None, :]), abs(c[:, None] - c[None, :]))
    nb = dist[cheb == 1].mean()
    allp = dist[cheb > 0].mean()
    return float(nb / allp)


def wall_units(t: NoveltyTrace) -> int:
    """Distinct units that win the plain-wall scans of trial ``t``."""
    return int(np.unique(t.winners[plain_mask(t)]).size)


def wins_per_unit(trials: Sequence[NoveltyTrace]) -> float:
    """Median, over units that win at all, of their wins per trial (over ``trials``)."""
    counts = [np.bincount(t.winners)[np.bincount(t.winners) > 0] for t in trials]
    return float(np.median(np.concatenate(counts)))


def first_encounter(trials: Sequence[NoveltyTrace], names: Sequence[str]) -> list[float]:
    """Novelty of the first scan that sees any of ``names`` in each trial (NaN if unseen)."""
    out = []
    for t in trials:
        m = np.flatnonzero(feature_mask(t, names))
        out.append(float(t.novelty[m[0]]) if m.size else math.nan)
    return out


def rehearsed(
    r: SeedResult, experiment: str, names: Sequence[str] | None = None, *, reach: int = 0
) -> float:
    """Share of the features' own scans in N1 of ``experiment`` won by a unit that also won in
    the learning trial before it (L1).

    ``names``: the features (default: every feature of N1's environment). "Own scans": labelled
    with one of them and not won by a unit that wins N1's plain wall. Near 1: the learning trial
    rehearses these units, so they cannot be forgotten however forgetting is counted.
    ``reach``: count a unit within this many grid steps (Chebyshev) of an L1 winner as
    rehearsed too (1: the neighbours that learn with the winner at radius 1).
    """
    trials = r.experiments[experiment]
    l1 = next(t for t in trials if t.name == "L1")
    n1 = next(t for t in trials if t.name == "N1")
    feats = sorted(n1.kinds) if names is None else list(names)
    wall = set(n1.winners[plain_mask(n1)].tolist())
    own = feature_mask(n1, feats) & np.array([w not in wall for w in n1.winners.tolist()])
    if not own.any():
        return math.nan
    cols = r.weights_after_exp1.shape[1]
    ur, uc = np.divmod(np.unique(l1.winners), cols)
    wr, wc = np.divmod(n1.winners[own], cols)
    steps = np.maximum(abs(wr[:, None] - ur[None, :]), abs(wc[:, None] - uc[None, :]))
    return float(np.mean(steps.min(axis=1) <= reach))


def rise_by_rehearsal(
    r: SeedResult, experiment: str, names: Sequence[str] | None = None
) -> tuple[float, float]:
    """Change of novelty from N1 to the last N trial at the features' own scans, split by
    whether their winning unit won in any learning trial of ``experiment``.

    Returns ``(rehearsed, not rehearsed)`` (NaN where a group is empty). If forgetting works as
    the paper says, the units that learning never touches recover (a rise) and the rehearsed
    ones do not.
    """
    trials = r.experiments[experiment]
    used = set(np.concatenate([t.winners for t in trials if t.learn]).tolist())
    ns = [t for t in trials if not t.learn and t.name != "N0"]
    means: dict[bool, list[float]] = {True: [], False: []}
    for n in (ns[0], ns[-1]):
        feats = sorted(n.kinds) if names is None else list(names)
        wall = set(n.winners[plain_mask(n)].tolist())
        own = feature_mask(n, feats) & np.array([w not in wall for w in n.winners.tolist()])
        reh = np.array([w in used for w in n.winners.tolist()], dtype=bool)
        for flag in (True, False):
            m = own & (reh if flag else ~reh)
            means[flag].append(float(n.novelty[m].mean()) if m.any() else math.nan)
    return means[True][1] - means[True][0], means[False][1] - means[False][0]


def closed_door_shared(r: SeedResult, reading: str = "state", *, reach: int = 0) -> float:
    """:func:`rehearsed` for the door that A* opens, in Experiment 2a (A*'s other doors are
    closed and alike, so learning in A* rehearses the closed door)."""
    key = f"exp2a/{reading}"
    l1 = next(t for t in r.experiments[key] if t.learn)
    return rehearsed(r, key, names_of_kind(l1.kinds, "open_door"), reach=reach)


#: Quantities reported in the evidence table, with their meaning.
EVIDENCE = {
    "neighbour_ratio": "neighbour / all-pairs weight distance after Experiment 1 (1 = unordered)",
    "habituated_units": "units habituated (y < 0.5) after Experiment 1",
    "open_door_units": "distinct units winning the open door's scans in A* L1 (whole state)",
    "open_door_winner_y": "mean novelty of the open door's scans in A* L1 (whole state)",
    "closed_door_shared": "share of the closed door's own scans in A (N1) won by a unit that also "
    "won in A* (L1), whole state",
    "a_features_shared": "share of A's features' own scans in A (N1) won by a unit that also "
    "won in B (L1), whole state",
    "closed_door_rise_rehearsed": "closed door, N1 -> N3 change at scans whose unit A* learning "
    "uses (whole state)",
    "closed_door_rise_unrehearsed": "closed door, N1 -> N3 change at scans whose unit A* "
    "learning never uses (whole state)",
    "a_features_rise_rehearsed": "A's features, N1 -> N3 change at scans whose unit B learning "
    "uses (whole state)",
    "a_features_rise_unrehearsed": "A's features, N1 -> N3 change at scans whose unit B learning "
    "never uses (whole state)",
    "wall_units_N3": "distinct units winning the plain wall in N3 of Experiment 1",
    "wins_per_unit_exp2a": "median wins of a winning unit per A* learning trial",
    "open_door_first_L1": "novelty at the first open-door scan, A* trial L1 (whole state)",
    "open_door_first_L3": "novelty at the first open-door scan, A* trial L3 (whole state)",
}


def measure(r: SeedResult) -> dict[str, float]:
    """The :data:`EVIDENCE` quantities of one seed."""
    exp2a = [t for t in r.experiments["exp2a/state"] if t.learn]
    doors = names_of_kind(exp2a[0].kinds, "open_door")
    first = first_encounter(exp2a, doors)
    m = feature_mask(exp2a[0], doors)
    door_rise = rise_by_rehearsal(r, "exp2a/state", doors)
    a_rise = rise_by_rehearsal(r, "exp2b/state")
    return {
        "closed_door_shared": closed_door_shared(r),
        "a_features_shared": rehearsed(r, "exp2b/state"),
        "closed_door_rise_rehearsed": door_rise[0],
        "closed_door_rise_unrehearsed": door_rise[1],
        "a_features_rise_rehearsed": a_rise[0],
        "a_features_rise_unrehearsed": a_rise[1],
        "neighbour_ratio": neighbour_ratio(r.weights_after_exp1),
        "habituated_units": float((r.efficacy_after_exp1 < 0.5).sum()),
        "open_door_units": float(np.unique(exp2a[0].winners[m]).size) if m.any() else math.nan,
        "open_door_winner_y": float(exp2a[0].novelty[m].mean()) if m.any() else math.nan,
        "wall_units_N3": float(wall_units(r.experiments["exp1"][-2])),
        "wins_per_unit_exp2a": wins_per_unit(exp2a),
        "open_door_first_L1": first[0],
        "open_door_first_L3": first[-1],
    }
