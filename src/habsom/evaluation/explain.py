"""What a scenario's scans look like, measured, and why a detector ahead of habsom wins there.

:func:`scenario_facts` measures, from a scenario's scans and labels alone (no detector):

``nn_novel``, ``nn_plain``
    median distance of the novel and of the plain test scans to the nearest learning scan;
``outside_novel``, ``outside_plain``
    share of novel and of plain test scans with at least one input outside the range that
    input spanned in the learning phase;
``changed``
    median number of inputs in which a novel scan differs from its nearest learning scan by
    more than plain scans' inputs do (their 95th percentile);
``event_scans``
    median length (scans) of an event, a run of labelled test scans;
``dim``, ``n_learn``, ``n_test``
    inputs per scan, learning and test scans.

:func:`gap_reason` turns these facts, the detectors' mechanisms and the measured AUROCs into
the reason a peer beats habsom's best on one scenario and protocol. Every clause it writes
states a measured number; which clauses appear depends on the numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["MECHANISMS", "gap_reason", "median_facts", "scenario_facts"]

Array = NDArray[np.float64]

#: How each kind of detector scores a scan (``DetectorSpec.name`` -> kind).
KINDS = {
    "ECOD": "per-input",
    "COPOD": "per-input",
    "KNN": "distance",
    "LocalOutlierFactor": "distance",
    "nearest-neighbour": "distance",
    "OneClassSVM": "kernel",
    "MiniSom": "map",
    "IsolationForest": "partition",
    "HalfSpaceTrees": "partition",
    "RobustRandomCutForest": "partition",
    "RSHash": "partition",
    "xStream": "partition",
    "LODA": "partition",
}

#: What each kind of detector exploits, in words (the clause after its name).
MECHANISMS = {
    "per-input": "scores each input's tail probability on its own",
    "distance": "scores the distance to the learned scans themselves (their nearest)",
    "kernel": "scores a scan against a kernel boundary around the learned scans",
    "map": "scores the distance to the nearest unit of a 10x10 map",
    "partition": "scores how quickly random splits or projections of the inputs isolate a scan",
}


def _nearest(A: Array, B: Array) -> tuple[Array, NDArray[np.intp]]:
    """Distance from each row of ``A`` to its nearest row of ``B``, and that row's index."""
    from scipy.spatial import cKDTree

    d, i = cKDTree(B).query(A, k=1)
    return np.asarray(d, dtype=np.float64), np.asarray(i, dtype=np.intp)


def scenario_facts(
    learn: Array,
    test: Array,
    labels: NDArray[np.bool_],
    events: Sequence[tuple[int, int]] = (),
) -> dict[str, float]:
    """The measured facts of a scenario (see the module's docstring); NaN where undefined.

    >>> rng = np.random.default_rng(0)
    >>> learn = rng.uniform(0.4, 0.6, (200, 8))
    >>> test = rng.uniform(0.45, 0.55, (50, 8))
    >>> test[:10, 0] = 0.05  # one input of ten scans changed far outside its range
    >>> labels = np.arange(50) < 10
    >>> f = scenario_facts(learn, test, labels, events=[(0, 10)])
    >>> f["outside_novel"], f["outside_plain"], f["event_scans"], f["nn_novel"] > 3 * f["nn_plain"]
    (1.0, 0.0, 10.0, True)
    """
    y = np.asarray(labels, dtype=bool)
    dist, idx = _nearest(test, learn)
    lo, hi = learn.min(axis=0), learn.max(axis=0)
    outside = ((test < lo) | (test > hi)).any(axis=1)
    diff = np.abs(test - learn[idx])
    nan = math.nan

    def med(x: Array) -> float:
        return float(np.median(x)) if len(x) else nan

    def share(x: NDArray[np.bool_]) -> float:
        return float(x.mean()) if len(x) else nan

    changed = nan
    if y.any() and (~y).any():
        usual = np.quantile(diff[~y], 0.95, axis=0)
        changed = med((diff[y] > usual).sum(axis=1).astype(np.float64))
    return {
        "nn_novel": med(dist[y]),
        "nn_plain": med(dist[~y]),
        "outside_novel": share(outside[y]),
        "outside_plain": share(outside[~y]),
        "changed": changed,
        "event_scans": med(np.array([b - a for a, b in events], dtype=np.float64)),
        "dim": float(test.shape[1]),
        "n_learn": float(len(learn)),
        "n_test": float(len(test)),
    }


def median_facts(per_seed: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Median of each fact over the seeds where it is finite (a fact finite in none is left out)."""
    out = {}
    for key in dict.fromkeys(k for s in per_seed for k in s):
        v = [s[key] for s in per_seed if key in s and math.isfinite(s[key])]
        if v:
            out[key] = float(np.median(v))
    return out


def gap_reason(
    *,
    peer: str,
    peer_auroc: float,
    habsom: str,
    habsom_auroc: float,
    protocol: str,
    facts: Mapping[str, float],
    ceiling: float | None,
    habsom_other_protocol: float | None,
    refit_block: int | None = None,
) -> str:
    """Why ``peer`` ranks the test scans better than habsom's best (``habsom``), in words.

    Built from the scenario's measured ``facts`` (:func:`scenario_facts`), the nearest-
    neighbour ``ceiling``'s AUROC, habsom's best AUROC under the other protocol and, for a
    batch peer streaming, the block of scans it scores between refits (``refit_block``).
    Which clauses appear depends on the numbers.
    """
    kind = KINDS.get(peer, "")
    nan = math.nan
    dim = int(facts.get("dim", 0)) or None
    clauses = [f"{peer} {MECHANISMS[kind]}" if kind in MECHANISMS else f"{peer} ranks them better"]
    on, op = facts.get("outside_novel", nan), facts.get("outside_plain", nan)
    ch = facts.get("changed", nan)
    nn_n, nn_p = facts.get("nn_novel", nan), facts.get("nn_plain", nan)
    streaming = protocol == "streaming"
    if kind == "per-input" and math.isfinite(on) and math.isfinite(op):
        text = (
            f"{on:.0%} of the novel scans have an input outside the range it spanned while "
            f"learning, against {op:.0%} of the plain test scans"
        )
        if math.isfinite(ch) and dim:
            text += (
                f", and a novel scan differs from its nearest learned scan in a median of "
                f"{ch:.0f} of its {dim} inputs"
            )
            if ch <= dim / 4:
                text += (
                    f": one distance over all {dim} inputs, which habsom's readouts use, "
                    "dilutes so few changed readings"
                )
        clauses.append(text)
    elif math.isfinite(nn_n) and math.isfinite(nn_p):
        ratio = nn_n / nn_p if nn_p > 0 else math.inf
        text = (
            f"the novel scans lie a median {nn_n:.3f} from the nearest learned scan, the plain "
            f"ones {nn_p:.3f} ({ratio:.1f}x)"
        )
        # The ceiling is the exact distance to the learning phase only when learning then
        # scoring; streaming, it has learned the test phase's earlier scans too.
        if not streaming and ceiling is not None and math.isfinite(ceiling):
            text += f"; the distance to the nearest learned scan reaches {ceiling:.3f}"
            if ceiling > habsom_auroc + 0.01 and not habsom.endswith("efficacy"):
                n = int(facts.get("n_learn", 0))
                text += (
                    f", habsom's best, which measures the distance to the nearest of at most "
                    f"100 units fitted to {n:,} learned scans, {habsom_auroc:.3f}: the map "
                    "is coarser than the scans that tell novel from plain"
                )
            elif ceiling < peer_auroc - 0.01:
                text += (
                    f", below {peer}'s {peer_auroc:.3f}: the ranking that wins here is not "
                    "closeness to the single nearest learned scan"
                )
        clauses.append(text)
    if kind == "map":
        clauses.append(
            f"{peer} is a map of 100 units too; it differs in how it learns: its Gaussian "
            "neighbourhood and learning rate shrink over the run, whose length it is told "
            "in advance, where habsom's maps learn at fixed rates with habituation"
        )
    ev = facts.get("event_scans", nan)
    if streaming and refit_block is not None and math.isfinite(ev):
        clauses.append(
            f"streaming, {peer} is refitted once every {refit_block} scans, so an event "
            f"(a median {ev:.0f} scans long) is mostly scored by a model that has not learned "
            "it, while habsom's models learn each scan right after scoring it"
        )
    other = "learn-then-score" if streaming else "streaming"
    if habsom_other_protocol is not None and habsom_other_protocol > habsom_auroc + 0.01:
        how = (
            "learning every test scan right after scoring it (novel ones too)"
            if streaming
            else "scoring with the learning phase's model frozen"
        )
        clauses.append(
            f"habsom's best reaches {habsom_other_protocol:.3f} under {other}, so "
            f"{how} costs it {habsom_other_protocol - habsom_auroc:.3f}"
        )
    return "; ".join(clauses)
