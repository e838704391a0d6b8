"""Does another novelty model reproduce Experiment 2? Measurements any model supports.

The reasoning tested for the Grow When Required network: a new perception (A*'s open door)
gets a *fresh* node instead of an already-habituated unit, and neighbours learn at ``eps_n``,
far below the winner's rate, so neither a full map nor neighbour rehearsal should hide the
open door or the forgetting of the closed one. Measured per seed, for any model (winners are
stable unit or node ids):

* :func:`fresh_share`: the share of the open door's scans in A* L1 won by a unit or node that
  won no scan of Experiment 1 (fresh to the robot's experience);
* :func:`~habsom.experiments.evidence.closed_door_shared`
  (``reach=0``): the share of the closed door's own scans in A N1 won by a unit or node that
  also won in A* L1 (rehearsed by learning in A*, so it cannot be forgotten);
* :func:`units_after_exp1`: units or nodes in the model after Experiment 1.

:func:`model_section` turns them, with the claims, into the report's section; its sentences
are computed from the numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from habsom.experiments.claims import ClaimResult, feature_mask, names_of_kind
from habsom.experiments.evidence import closed_door_shared
from habsom.experiments.protocol import SeedResult

__all__ = ["MODEL_EVIDENCE", "fresh_share", "measure", "model_section", "units_after_exp1"]

#: The quantities of :func:`measure`, with their meaning.
MODEL_EVIDENCE = {
    "units_after_exp1": "units or nodes after Experiment 1",
    "fresh_share": "share of the open door's scans in A* L1 won by a unit or node that won "
    "nothing in Experiment 1 (whole state)",
    "open_door_novelty_L1": "mean novelty of the open door's scans in A* L1 (whole state)",
    "closed_door_shared": "share of the closed door's own scans in A (N1) won by a unit or node "
    "that also won in A* (L1), whole state",
}


def units_after_exp1(r: SeedResult) -> float:
    """Units (SOM) or nodes (GWR) in the model after Experiment 1."""
    w = r.weights_after_exp1
    return float(np.prod(w.shape[:-1]))


def fresh_share(r: SeedResult, reading: str = "state") -> float:
    """Share of the open door's scans in A* L1 whose winner won no scan of Experiment 1."""
    trials = r.experiments[f"exp2a/{reading}"]
    l1 = next(t for t in trials if t.learn)
    m = feature_mask(l1, names_of_kind(l1.kinds, "open_door"))
    if not m.any():
        return math.nan
    seen = set(np.concatenate([t.winners for t in r.experiments["exp1"]]).tolist())
    return float(np.mean([w not in seen for w in l1.winners[m].tolist()]))


def measure(r: SeedResult) -> dict[str, float]:
    """The :data:`MODEL_EVIDENCE` quantities of one seed."""
    l1 = next(t for t in r.experiments["exp2a/state"] if t.learn)
    m = feature_mask(l1, names_of_kind(l1.kinds, "open_door"))
    return {
        "units_after_exp1": units_after_exp1(r),
        "fresh_share": fresh_share(r),
        "open_door_novelty_L1": float(l1.novelty[m].mean()) if m.any() else math.nan,
        "closed_door_shared": closed_door_shared(r),
    }


def _median(values: Sequence[float]) -> float:
    a = np.asarray(values, dtype=float)
    a = a[~np.isnan(a)]
    return float(np.median(a)) if a.size else math.nan


def _fmt(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:.3g}"


def model_section(
    names: Sequence[str],
    results: Mapping[str, Sequence[SeedResult]],
    claims: Mapping[str, Sequence[ClaimResult]],
    titles: Mapping[str, str],
    model: str,
) -> list[str]:
    """The report's section on ``model`` (a configuration name among ``names``) beside the
    others: Experiment 2's claims, the evidence, and what they say (computed)."""
    ev = {
        n: {k: _median([measure(r)[k] for r in results[n]]) for k in MODEL_EVIDENCE} for n in names
    }
    by = {n: {c.id: c for c in claims[n]} for n in names}
    e2 = [c.id for c in claims[model] if c.id.startswith("e2")]
    lines = [
        f"## Another model: does `{model}` reproduce Experiment 2?",
        "",
        f"`{model}`: {titles[model]}. The reasoning tested: a new perception gets a fresh, "
        "un-habituated node instead of an already-habituated unit, and neighbours learn far "
        "slower than the winner, so neither a full map nor neighbour rehearsal should hide the "
        "open door or the forgetting of the closed one.",
        "",
        "| Experiment 2 claim | " + " | ".join(f"`{n}`" for n in names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for cid in e2:
        cells = []
        for n in names:
            c = by[n][cid]
            cells.append(
                f"{'✔' if c.passed else '✘'} {c.fraction_of_seeds:.0%} "
                f"(change {_fmt(c.measured.get('change', math.nan))})"
            )
        lines.append(f"| `{cid}` | " + " | ".join(cells) + " |")
    lines += ["", "| quantity (median over seeds) | " + " | ".join(f"`{n}`" for n in names) + " |"]
    lines.append("|---|" + "---|" * len(names))
    for k, meaning in MODEL_EVIDENCE.items():
        lines.append(f"| {meaning} | " + " | ".join(_fmt(ev[n][k]) for n in names) + " |")
    lines += ["", *_why(model, ev[model], by[model], ev.get("paper"))]
    return lines


def _why(
    model: str,
    ev: Mapping[str, float],
    by: Mapping[str, ClaimResult],
    paper: Mapping[str, float] | None,
) -> list[str]:
    """Sentences that follow the numbers: which part of the reasoning holds for ``model``."""
    out = []
    for reading in ("weights", "state"):
        learned = by[f"e2-door-learned:{reading}"]
        forgotten = by[f"e2-door-forgotten:{reading}"]
        out.append(
            f"- `:{reading}`: the open door is "
            + ("learned" if learned.passed else "not learned by the claim's test")
            + f" (change {_fmt(learned.measured['change'])}); the closed door is "
            + ("forgotten" if forgotten.passed else "not forgotten by the claim's test")
            + f" (change {_fmt(forgotten.measured['change'])}; plain wall quiet in at least "
            f"{forgotten.measured['plain_quiet_min']:.0%} of every A trial's scans)."
        )
    fresh, shared = ev["fresh_share"], ev["closed_door_shared"]
    if not math.isnan(fresh):
        p = "" if paper is None else f" (the paper's filter: {_fmt(paper['fresh_share'])})"
        out.append(
            f"- A fresh node for the open door: {fresh:.0%} of its scans in A* L1 are won by a "
            f"unit or node that won nothing in Experiment 1{p}: the first half of the reasoning "
            + ("holds." if fresh >= 0.5 else "does not hold: most go to units it already had.")
        )
    if not math.isnan(shared):
        p = "" if paper is None else f" (the paper's filter: {_fmt(paper['closed_door_shared'])})"
        out.append(
            f"- Rehearsal of the closed door: {shared:.0%} of its own scans in A are won by a unit "
            f"or node that also won in A*{p}; "
            + (
                "learning in A* keeps rehearsing it, so its forgetting stays hidden."
                if shared >= 0.5
                else "most of them are not rehearsed by learning in A*, so rehearsal cannot "
                "hide their forgetting."
            )
        )
    return out
