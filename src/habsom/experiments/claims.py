"""The paper's claims as pure functions of novelty and labels, with fixed thresholds.

Every claim is measured on each seed (its *quantities*), then tested on the median of each
quantity over the seeds (``passed``) and on every seed alone (``fraction_of_seeds``).

Definitions (fixed before any run; never adjusted to make a claim pass):

* a scan is *quiet* when its novelty is below :data:`QUIET` (0.2);
* a scan is *plain wall* when it carries no feature label;
* a feature's *response* in a trial is the mean novelty over the scans labelled with it;
  its *peak* is the highest novelty among them (for several features, the mean of their
  peaks). The claims use the mean; the peak is reported beside it;
* a response *falls* (*rises*) over a series of trials when the last trial's is below
  (above) the first's by at least :data:`DELTA` (0.05, a quarter of the quiet threshold).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.core.habituation import curve
from habsom.experiments.errors import ExperimentError
from habsom.experiments.protocol import READINGS, NoveltyTrace, SeedResult

__all__ = [
    "CLAIM_IDS",
    "DELTA",
    "QUIET",
    "ClaimDef",
    "ClaimResult",
    "claim_defs",
    "evaluate",
    "feature_mask",
    "plain_mask",
    "quiet_fraction",
    "recovery_from_curve",
    "response",
]

QUIET = 0.2
DELTA = 0.05
QUIET_FRACTION = 0.9
RATIO = 2.0
WALL_FAST_M = 2.0
# Floor of a denominator (plain-wall novelty) in a ratio; with the paper's unit stimulus no
# efficacy falls below y0 - 1/alpha = 0.048, so the floor only matters for S = d.
_FLOOR = 1e-3

Quantities = dict[str, float]


# ---------------------------------------------------------------- primitives
def plain_mask(t: NoveltyTrace) -> NDArray[np.bool_]:
    """Scans that see no feature."""
    return np.array([len(lab) == 0 for lab in t.labels], dtype=bool)


def feature_mask(t: NoveltyTrace, names: Sequence[str]) -> NDArray[np.bool_]:
    """Scans that see any of the features ``names``."""
    want = set(names)
    return np.array([bool(want.intersection(lab)) for lab in t.labels], dtype=bool)


def quiet_fraction(novelty: NDArray[np.float64]) -> float:
    """Fraction of scans with novelty below :data:`QUIET` (NaN for no scans).

    >>> quiet_fraction(np.array([0.05, 0.1, 0.5, 0.19]))
    0.75
    """
    return float(np.mean(novelty < QUIET)) if novelty.size else math.nan


def response(t: NoveltyTrace, names: Sequence[str]) -> tuple[float, float]:
    """``(mean, peak)`` novelty at the features ``names`` in trial ``t`` (NaN if unseen).

    The mean is over every scan labelled with any of them; the peak is each seen feature's
    highest novelty, averaged over the seen features.
    """
    m = feature_mask(t, names)
    if not m.any():
        return math.nan, math.nan
    peaks = [
        float(t.novelty[feature_mask(t, [n])].max()) for n in names if feature_mask(t, [n]).any()
    ]
    return float(t.novelty[m].mean()), float(np.mean(peaks))


def names_of_kind(kinds: Mapping[str, str], *wanted: str) -> list[str]:
    """Feature names whose kind is one of ``wanted`` (sorted)."""
    return sorted(n for n, k in kinds.items() if k in wanted)


def recovery_from_curve(tau: float = 100.0, alpha: float = 1.05, y0: float = 1.0) -> int:
    """Presentations (S=0) from full habituation ``y0 - 1/alpha`` to ``0.95 y0``, by iteration."""
    y = curve(np.zeros(100_000), tau=tau, alpha=alpha, y0=y0, y_start=y0 - 1.0 / alpha)
    hit = np.flatnonzero(y >= 0.95 * y0)
    return int(hit[0]) if hit.size else -1


def _series(
    trials: Sequence[NoveltyTrace], measure: Callable[[NoveltyTrace], tuple[float, float]]
) -> Quantities:
    first, last = measure(trials[0]), measure(trials[-1])
    return {
        "first": first[0],
        "last": last[0],
        "change": last[0] - first[0],
        "peak_first": first[1],
        "peak_last": last[1],
        "peak_change": last[1] - first[1],
    }


def _trials(r: SeedResult, exp: str, prefix: str) -> list[NoveltyTrace]:
    return [t for t in r.experiments[exp] if t.name.startswith(prefix) and t.name != "N0"]


# ---------------------------------------------------------------- the claims
def _fig1(_: SeedResult) -> Quantities:
    return {"presentations": float(recovery_from_curve())}


def _learns_a(r: SeedResult) -> Quantities:
    n = _trials(r, "exp1", "N")
    return {
        "mean_N1": float(n[0].novelty.mean()),
        "mean_Nlast": float(n[-1].novelty.mean()),
        "quiet_Nlast": quiet_fraction(n[-1].novelty),
    }


def _wall_fast(r: SeedResult) -> Quantities:
    t = r.trial("exp1", "L1")
    m = plain_mask(t)
    nov, dist = t.novelty[m], t.distance_m[m]
    below = np.flatnonzero(nov < QUIET)
    if not below.size:
        return {"first_quiet_m": math.inf, "median_after": math.nan}
    i = int(below[0])
    after = nov[i + 1 :]
    return {
        "first_quiet_m": float(dist[i]),
        "median_after": float(np.median(after)) if after.size else math.nan,
    }


def _b_doors(r: SeedResult) -> Quantities:
    t = r.trial("exp1", "B")
    doors = names_of_kind(t.kinds, "door")
    mean, peak = response(t, doors)
    plain = t.novelty[plain_mask(t)]
    pm = float(plain.mean()) if plain.size else math.nan
    return {
        "door_mean": mean,
        "door_peak": peak,
        "plain_mean": pm,
        "ratio": mean / max(pm, _FLOOR),
        "ratio_peak": peak / max(pm, _FLOOR),
        "plain_quiet": quiet_fraction(plain),
    }


def _control(r: SeedResult) -> Quantities:
    after_a = float(r.trial("exp1", "B").novelty.mean())
    after_c = float(r.trial("control", "B").novelty.mean())
    return {
        "mean_B_after_control": after_c,
        "mean_B_after_A": after_a,
        "ratio": after_c / max(after_a, _FLOOR),
    }


def _open_doors(r: SeedResult, reading: str) -> list[str]:
    lt = _trials(r, f"exp2a/{reading}", "L")
    return names_of_kind(lt[0].kinds, "open_door")


def _door_learned(reading: str) -> Callable[[SeedResult], Quantities]:
    def q(r: SeedResult) -> Quantities:
        names = _open_doors(r, reading)
        return _series(_trials(r, f"exp2a/{reading}", "L"), lambda t: response(t, names))

    return q


def _door_forgotten(reading: str) -> Callable[[SeedResult], Quantities]:
    def q(r: SeedResult) -> Quantities:
        names = _open_doors(r, reading)
        trials = _trials(r, f"exp2a/{reading}", "N")
        out = _series(trials, lambda t: response(t, names))
        out["plain_quiet_min"] = min(quiet_fraction(t.novelty[plain_mask(t)]) for t in trials)
        return out

    return q


def _b_learned(reading: str) -> Callable[[SeedResult], Quantities]:
    def q(r: SeedResult) -> Quantities:
        def whole(t: NoveltyTrace) -> tuple[float, float]:
            return float(t.novelty.mean()), float(t.novelty.max())

        return _series(_trials(r, f"exp2b/{reading}", "L"), whole)

    return q


def _a_forgotten(reading: str) -> Callable[[SeedResult], Quantities]:
    def q(r: SeedResult) -> Quantities:
        trials = _trials(r, f"exp2b/{reading}", "N")
        names = sorted(trials[0].kinds)
        return _series(trials, lambda t: response(t, names))

    return q


@dataclass(frozen=True)
class ClaimDef:
    """One claim: what the paper says, how habsom measures it, and the test."""

    id: str
    claim: str
    threshold: str
    uses: str
    quantities: Callable[[SeedResult], Quantities]
    test: Callable[[Quantities], bool]


def _falls(q: Quantities) -> bool:
    return q["change"] <= -DELTA


def _rises(q: Quantities) -> bool:
    return q["change"] >= DELTA


def claim_defs() -> list[ClaimDef]:
    """All claims, Experiment 2's once per reading (ids ``e2-...:weights`` / ``:state``)."""
    defs = [
        ClaimDef(
            "fig1-recovery",
            "With tau = 100 a perception recovers from complete habituation in about 280 "
            "presentations (to 95% of y0).",
            "280 +/- 5 presentations",
            "Stanley's equation iterated from y0 - 1/alpha with S = 0",
            _fig1,
            lambda q: abs(q["presentations"] - 280) <= 5,
        ),
        ClaimDef(
            "e1-learns-a",
            "After three learning trials in A the filter finds nothing novel: novelty falls "
            "from N1 to N3.",
            f"mean(N1) > mean(N3) and N3 quiet (< {QUIET}) in >= {QUIET_FRACTION:.0%} of scans",
            "mean over all scans of each trial",
            _learns_a,
            lambda q: q["mean_N1"] > q["mean_Nlast"] and q["quiet_Nlast"] >= QUIET_FRACTION,
        ),
        ClaimDef(
            "e1-wall-fast",
            "Where the robot perceives only wall, it rapidly learns to recognise this (L1).",
            f"plain wall first below {QUIET} within {WALL_FAST_M:g} m of L1, and the median "
            f"plain-wall scan after that point below {QUIET}",
            "plain-wall scans of L1",
            _wall_fast,
            lambda q: q["first_quiet_m"] <= WALL_FAST_M and q["median_after"] < QUIET,
        ),
        ClaimDef(
            "e1-b-doors",
            "Trained in A, the only things found novel in B are its doorways.",
            f"mean novelty on B's door scans >= {RATIO:g}x plain wall, and plain wall quiet in "
            f">= {QUIET_FRACTION:.0%} of its scans",
            "mean over the door scans (peak reported as ratio_peak)",
            _b_doors,
            lambda q: q["ratio"] >= RATIO and q["plain_quiet"] >= QUIET_FRACTION,
        ),
        ClaimDef(
            "e1-control",
            "After training in the control environment, B is considerably more novel than "
            "after training in A.",
            f"mean novelty of B after control >= {RATIO:g}x mean novelty of B after A",
            "mean over all scans of B",
            _control,
            lambda q: q["ratio"] >= RATIO,
        ),
    ]
    for reading in READINGS:
        defs += [
            ClaimDef(
                f"e2-door-learned:{reading}",
                "The open door of A* is initially novel but is learned over the three "
                "learning trials.",
                f"response at the open door falls from L1 to L3 by >= {DELTA:g}",
                "mean over the open door's scans (peak reported)",
                _door_learned(reading),
                _falls,
            ),
            ClaimDef(
                f"e2-door-forgotten:{reading}",
                "The closed door is found progressively more novel in the non-learning A "
                "trials, while nothing else is detected.",
                f"response at the closed door rises from N1 to N3 by >= {DELTA:g}, and plain "
                f"wall quiet in >= {QUIET_FRACTION:.0%} of scans of every A trial",
                "mean over the door's scans (peak reported)",
                _door_forgotten(reading),
                lambda q: _rises(q) and q["plain_quiet_min"] >= QUIET_FRACTION,
            ),
            ClaimDef(
                f"e2-b-learned:{reading}",
                "B is initially novel but is learned over its learning trials.",
                f"mean novelty of the B learning trials falls from L1 to L3 by >= {DELTA:g}",
                "mean over all scans (peak reported)",
                _b_learned(reading),
                _falls,
            ),
            ClaimDef(
                f"e2-a-forgotten:{reading}",
                "A, recognised at first, becomes more novel at its own features (crack, "
                "doors) over the interleaved A trials.",
                f"response at A's features rises from N1 to N3 by >= {DELTA:g}",
                "mean over the scans of A's features (peak reported)",
                _a_forgotten(reading),
                _rises,
            ),
        ]
    return defs


#: Every claim id, in the report's order.
CLAIM_IDS = tuple(d.id for d in claim_defs())


@dataclass(frozen=True)
class ClaimResult:
    """A claim evaluated over seeds.

    ``measured`` holds each quantity's median over the seeds, ``spread`` its 10th, 25th,
    75th and 90th percentiles, ``passed`` the test on the medians and ``fraction_of_seeds``
    the fraction of seeds on which the test passes alone.
    """

    id: str
    claim: str
    threshold: str
    uses: str
    measured: dict[str, float]
    spread: dict[str, tuple[float, float, float, float]]
    passed: bool
    fraction_of_seeds: float


def _safe_test(test: Callable[[Quantities], bool], q: Quantities) -> bool:
    try:
        return bool(test(q))
    except (KeyError, ValueError):
        return False


def evaluate(results: Sequence[SeedResult]) -> list[ClaimResult]:
    """Evaluate every claim over the seeds of one variant (NaN quantities fail their test)."""
    if not results:
        raise ExperimentError("no seeds to evaluate")
    out = []
    for d in claim_defs():
        per_seed = [d.quantities(r) for r in results]
        keys = list(per_seed[0])
        med: dict[str, float] = {}
        spread: dict[str, tuple[float, float, float, float]] = {}
        for k in keys:
            vals = np.array([q[k] for q in per_seed], dtype=float)
            ok = vals[~np.isnan(vals)]
            if ok.size == 0:
                med[k] = math.nan
                spread[k] = (math.nan,) * 4
                continue
            med[k] = float(np.median(ok))
            # "nearest" keeps infinite values (a wall never quiet) out of any interpolation.
            p = np.percentile(ok, [10, 25, 75, 90], method="nearest")
            spread[k] = (float(p[0]), float(p[1]), float(p[2]), float(p[3]))
        passed = _safe_test(d.test, med)
        frac = float(np.mean([_safe_test(d.test, q) for q in per_seed]))
        out.append(ClaimResult(d.id, d.claim, d.threshold, d.uses, med, spread, passed, frac))
    return out
