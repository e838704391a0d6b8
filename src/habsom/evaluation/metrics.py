"""Detection metrics: ranking quality, delay to the first alarm, false alarms.

AUROC and AUPRC rank the test scans by score and need no threshold; ties count half (the
Mann-Whitney statistic), as in scikit-learn's ``roc_auc_score``, and the AUPRC is the
average precision (``average_precision_score``): ``sum_k (R_k - R_{k-1}) P_k`` over the
distinct score thresholds. The alarm metrics use one threshold per run, set without labels
from the learning phase: a quantile of its scores (:func:`threshold`), or the lowest
threshold that keeps its alarms within a false-alarm budget (:func:`budget_threshold`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.evaluation.errors import EvaluationError

__all__ = [
    "BUDGET",
    "AlarmStats",
    "alarm_stats",
    "auprc",
    "auroc",
    "budget_threshold",
    "roc_curve",
    "threshold",
]

#: The false-alarm budget of the event headline: at most one alarm per this much route,
#: by position unit (10 m where the robot's odometry gives metres, else 100 scans).
BUDGET = {"m": 10.0, "scan": 100.0}


def _checked(labels: ArrayLike, scores: ArrayLike) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    y = np.asarray(labels, dtype=bool)
    s = np.asarray(scores, dtype=np.float64)
    if y.ndim != 1 or s.shape != y.shape:
        raise EvaluationError(
            f"labels {y.shape} and scores {s.shape} must be 1-d and the same length"
        )
    if not np.isfinite(s).all():
        raise EvaluationError("scores must be finite (a NaN or infinite score cannot be ranked)")
    return y, s


def auroc(labels: ArrayLike, scores: ArrayLike) -> float:
    """Area under the ROC curve: P(score of a novel scan > score of a plain one), ties half.

    NaN when the labels hold one class only.

    >>> auroc([0, 0, 1, 1], [0.1, 0.4, 0.35, 0.8])
    0.75
    """
    y, s = _checked(labels, scores)
    n_pos = int(y.sum())
    n_neg = len(y) - n_pos
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(s, kind="mergesort")
    ranks = np.empty(len(s))
    sorted_s = s[order]
    # Mid-ranks for ties: every member of a tied group gets the group's mean rank.
    _, first, counts = np.unique(sorted_s, return_index=True, return_counts=True)
    mid = first + (counts + 1) / 2.0
    ranks[order] = np.repeat(mid, counts)
    u = ranks[y].sum() - n_pos * (n_pos + 1) / 2.0
    return float(u / (n_pos * n_neg))


def _thresholded(
    y: NDArray[np.bool_], s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """True and false positives at each distinct threshold, highest first, and the thresholds."""
    order = np.argsort(-s, kind="mergesort")
    s, y = s[order], y[order]
    last = np.flatnonzero(np.diff(s) != 0)
    idx = np.concatenate([last, [len(s) - 1]])
    tp = np.cumsum(y)[idx].astype(np.float64)
    fp = (idx + 1 - tp).astype(np.float64)
    return tp, fp, s[idx]


def auprc(labels: ArrayLike, scores: ArrayLike) -> float:
    """Area under the precision-recall curve, as average precision; NaN without positives.

    >>> round(auprc([0, 0, 1, 1], [0.1, 0.4, 0.35, 0.8]), 4)
    0.8333
    """
    y, s = _checked(labels, scores)
    n_pos = int(y.sum())
    if n_pos == 0:
        return float("nan")
    tp, fp, _ = _thresholded(y, s)
    precision = tp / (tp + fp)
    recall = tp / n_pos
    return float(np.sum(np.diff(np.concatenate([[0.0], recall])) * precision))


def roc_curve(
    labels: ArrayLike, scores: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """False and true positive rates at each distinct threshold, from ``(0, 0)`` to ``(1, 1)``."""
    y, s = _checked(labels, scores)
    tp, fp, _ = _thresholded(y, s)
    n_pos, n_neg = max(int(y.sum()), 1), max(len(y) - int(y.sum()), 1)
    return np.concatenate([[0.0], fp / n_neg]), np.concatenate([[0.0], tp / n_pos])


def threshold(calibration: ArrayLike, quantile: float = 0.99) -> float:
    """The alarm threshold: the ``quantile`` of scores of plain (learning-phase) scans.

    No labels are used: the learning phase is by construction free of what the test adds.
    """
    c = np.asarray(calibration, dtype=np.float64)
    c = c[np.isfinite(c)]
    if c.size == 0:
        raise EvaluationError("no finite calibration score to set a threshold from")
    return float(np.quantile(c, quantile))


def budget_threshold(calibration: ArrayLike, steps: ArrayLike, per: float) -> float:
    """The lowest threshold at which plain scans give at most one alarm per ``per`` of route.

    ``calibration``: scores of plain (learning-phase) scans; ``steps``: the route each
    stands for (metres, or 1 a scan). ``k = floor(route / per)`` alarms are allowed over
    the route of the finite scores, and the threshold is the ``k+1``-th highest score: at
    most ``k`` scores lie above it (an alarm is ``score > threshold``), and any lower
    threshold would let a ``k+1``-th through. No labels are used.

    >>> budget_threshold([0.1, 0.9, 0.5, 0.7], [5.0] * 4, 10.0)  # 20 m: two alarms allowed
    0.5
    >>> budget_threshold([0.1, 0.9, 0.5, 0.7], [1.0] * 4, 100.0)  # none allowed
    0.9
    """
    c = np.asarray(calibration, dtype=np.float64)
    w = np.asarray(steps, dtype=np.float64)
    if c.ndim != 1 or w.shape != c.shape:
        raise EvaluationError(f"calibration scores {c.shape} and steps {w.shape} do not match")
    if not (math.isfinite(per) and per > 0):
        raise EvaluationError(f"false-alarm budget per={per!r} must be a positive number")
    ok = np.isfinite(c)
    if not ok.any():
        raise EvaluationError("no finite calibration score to set a threshold from")
    c = np.sort(c[ok])[::-1]
    k = min(math.floor(round(float(w[ok].sum()) / per, 9)), len(c) - 1)
    return float(c[k])


@dataclass(frozen=True)
class AlarmStats:
    """What one threshold does on the test phase.

    Attributes
    ----------
    delays : tuple of int or None
        Per event: scans from its first labelled scan to the first alarm within the event;
        ``None`` where the event ends without an alarm (missed).
    detected : float
        Fraction of events with an alarm.
    median_delay : float
        Median delay (scans) over detected events; NaN when none is.
    false_alarms : int
        Alarms on unlabelled scans.
    false_alarm_rate : float
        ``false_alarms`` per unlabelled scan.
    false_alarms_per_10m : float or None
        ``false_alarms`` per 10 m of unlabelled route, where positions are in metres.
    """

    delays: tuple[int | None, ...]
    detected: float
    median_delay: float
    false_alarms: int
    false_alarm_rate: float
    false_alarms_per_10m: float | None


def alarm_stats(
    labels: ArrayLike,
    scores: ArrayLike,
    thr: float,
    events: Sequence[tuple[int, int]],
    *,
    step_m: ArrayLike | None = None,
) -> AlarmStats:
    """Alarms (``score > thr``) against the labels: delay per event and false alarms.

    ``step_m``: route length each test scan stands for (m); with it, false alarms are also
    counted per 10 m of unlabelled route.

    >>> s = alarm_stats([0, 1, 1, 0, 0], [0.0, 0.2, 0.9, 0.8, 0.1], 0.5, [(1, 3)])
    >>> s.delays, s.false_alarms
    ((1,), 1)
    """
    y, s = _checked(labels, scores)
    alarm = s > thr
    delays: list[int | None] = []
    for a, b in events:
        hits = np.flatnonzero(alarm[a:b])
        delays.append(int(hits[0]) if hits.size else None)
    found = [d for d in delays if d is not None]
    plain = ~y
    fa = int((alarm & plain).sum())
    per10: float | None = None
    if step_m is not None:
        metres = float(np.asarray(step_m, dtype=np.float64)[plain].sum())
        per10 = 10.0 * fa / metres if metres > 0 else float("nan")
    return AlarmStats(
        delays=tuple(delays),
        detected=len(found) / len(delays) if delays else float("nan"),
        median_delay=float(np.median(found)) if found else float("nan"),
        false_alarms=fa,
        false_alarm_rate=fa / int(plain.sum()) if plain.any() else float("nan"),
        false_alarms_per_10m=per10,
    )
