"""A slow, plain-Python reference of the GWR specification (docs/gwr.md), independent of
habsom's code: dicts and lists of floats, explicit loops, no numpy in the arithmetic.

Written from the spec's numbered steps, not from the kernels. Nodes live in a dict keyed by
id; edges in a dict keyed by ``(i, j)`` with ``i < j``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from tests.models.naive_range import RANGE_READOUTS, NaiveRange


class NaiveGWR:
    def __init__(
        self,
        initial: Sequence[Sequence[float]],
        *,
        activity_threshold: float | str = 0.95,
        firing_threshold: float = 0.1,
        eps_winner: float = 0.1,
        eps_neighbour: float = 0.01,
        alpha: float = 1.05,
        y0: float = 1.0,
        tau_winner: float = 1.0 / 0.3,
        tau_neighbour: float = 10.0,
        tau_recover: float = 100.0,
        max_age: int = 50,
        max_nodes: int = 1000,
        calibration_window: int = 200,
        calibration_quantile: float = 0.9,
        novelty: str = "efficacy",
        scale: float | str = "auto",
        scale_quantile: float = 0.5,
        scale_window: int = 1000,
        scale_refresh: int = 100,
    ) -> None:
        self.w: dict[int, list[float]] = {i: [float(v) for v in u] for i, u in enumerate(initial)}
        self.h: dict[int, float] = {i: y0 for i in self.w}
        self.edges: dict[tuple[int, int], int] = {}
        self.a_auto = activity_threshold == "auto"
        self.s_auto = scale == "auto"
        self.a_t = 0.0 if self.a_auto else float(activity_threshold)
        self.scale = math.nan if self.s_auto else float(scale)
        # the automatic scale: a ring of the last scale_window winner distances
        self.ring: list[float] = [0.0] * scale_window
        self.recorded = 0
        self.s_q, self.s_refresh = scale_quantile, scale_refresh
        self.h_t = firing_threshold
        self.eps_b, self.eps_n = eps_winner, eps_neighbour
        self.alpha, self.y0 = alpha, y0
        self.tau_b, self.tau_n, self.tau_r = tau_winner, tau_neighbour, tau_recover
        self.a_max = max_age
        self.max_nodes = max_nodes
        self.window = calibration_window if self.a_auto else 0
        self.quantile = calibration_quantile
        self.seen: list[list[float]] = []
        self.novelty = novelty
        self.refused = 0
        self.ranged = novelty in RANGE_READOUTS
        dim = len(initial[0])
        self.range = NaiveRange(
            dim, novelty, scale, scale_quantile, scale_window, scale_refresh, y0, alpha
        )

    # -- helpers -------------------------------------------------------------------------
    @staticmethod
    def key(i: int, j: int) -> tuple[int, int]:
        return (i, j) if i < j else (j, i)

    def neighbours(self, s: int) -> list[int]:
        return sorted(j for e in self.edges for j in e if s in e and j != s)

    def stanley(self, h: float, stim: float, tau: float) -> float:
        return h + (self.alpha * (self.y0 - h) - stim) / tau

    def readout(self, dist: float, h: float) -> float:
        if self.novelty == "efficacy":
            return h
        if dist == 0.0:
            mismatch = 0.0
        elif math.isnan(self.scale):
            mismatch = 1.0
        else:
            mismatch = 1.0 - math.exp(-dist / self.scale)
        if self.novelty == "mismatch":
            return mismatch
        floor = self.y0 - 1.0 / self.alpha
        e = min(max((h - floor) / (self.y0 - floor), 0.0), 1.0)
        return 1.0 - (1.0 - mismatch) * (1.0 - e)

    def record(self, dist: float) -> None:
        """The automatic scale: record the distance, recompute the quantile when due."""
        w = len(self.ring)
        self.ring[self.recorded % w] = dist
        self.recorded += 1
        n = self.recorded
        if n <= self.s_refresh or n % self.s_refresh == 0:
            m = min(n, w)
            k = min(max(math.ceil(self.s_q * m) - 1, 0), m - 1)
            self.scale = sorted(self.ring[:m])[k]

    # -- the step ------------------------------------------------------------------------
    def step(
        self, x: Sequence[float], learn: bool = True, forget: bool = True
    ) -> tuple[float, int, float, float]:
        """Novelty, winner, distance and the winner's firing counter, read before any update."""
        x = [float(v) for v in x]
        # 1. squared distances; s then t in the order (d, id).
        d = {}
        for i, wi in self.w.items():
            total = 0.0
            for a, b in zip(wi, x, strict=True):
                total += (a - b) * (a - b)
            d[i] = total
        order = sorted(d, key=lambda i: (d[i], i))
        s, t = order[0], order[1]
        dist = math.sqrt(d[s])
        hs = self.h[s]
        # 2. the novelty.
        novelty = self.range.read(x, self.w[s], hs) if self.ranged else self.readout(dist, hs)
        if not learn:
            return novelty, s, dist, hs
        if self.s_auto:
            self.record(dist)
            if self.ranged:
                self.range.record(x, self.w[s])
        # 3. calibration of the "auto" settings on the first learning scans.
        if len(self.seen) < self.window:
            self.seen.append(x)
            if len(self.seen) == self.window:
                steps = []
                for u, v in zip(self.seen, self.seen[1:], strict=False):
                    acc = 0.0
                    for a, b in zip(v, u, strict=True):
                        acc += (a - b) * (a - b)
                    steps.append(math.sqrt(acc))
                steps.sort()
                rank = min(max(math.ceil(self.quantile * len(steps)) - 1, 0), len(steps) - 1)
                self.a_t = math.exp(-steps[rank])
        # 4. the edge s-t, made or its age reset.
        self.edges[self.key(s, t)] = 0
        # 5. insertion, or adaptation of s and its neighbours.
        a = math.exp(-dist)
        inserted = False
        if a < self.a_t and hs < self.h_t:
            free = [i for i in range(self.max_nodes) if i not in self.w]
            if free:
                r = free[0]
                self.w[r] = [(ws + xk) / 2.0 for ws, xk in zip(self.w[s], x, strict=True)]
                self.h[r] = self.y0
                self.edges[self.key(r, s)] = 0
                self.edges[self.key(r, t)] = 0
                del self.edges[self.key(s, t)]
                inserted = True
            else:
                self.refused += 1
        if not inserted:
            old = dict(self.h)
            e = self.eps_b * old[s]
            self.w[s] = [ws + e * (xk - ws) for ws, xk in zip(self.w[s], x, strict=True)]
            for j in self.neighbours(s):
                e = self.eps_n * old[j]
                self.w[j] = [wj + e * (xk - wj) for wj, xk in zip(self.w[j], x, strict=True)]
        # 6. every edge of s ages by one.
        for k in list(self.edges):
            if s in k:
                self.edges[k] += 1
        # 7. habituation: s (tau_winner), its neighbours (tau_neighbour), S = 1; with
        #    forgetting every other node recovers (S = 0, tau_recover).
        nb = set(self.neighbours(s))
        new = {}
        for i, hi in self.h.items():
            if i == s:
                new[i] = self.stanley(hi, 1.0, self.tau_b)
            elif i in nb:
                new[i] = self.stanley(hi, 1.0, self.tau_n)
            elif forget:
                new[i] = self.stanley(hi, 0.0, self.tau_r)
            else:
                new[i] = hi
        self.h = new
        # 8. every edge older than a_max goes, then every node without an edge.
        self.edges = {k: v for k, v in self.edges.items() if v <= self.a_max}
        linked = {i for k in self.edges for i in k}
        for i in list(self.w):
            if i not in linked:
                del self.w[i]
                del self.h[i]
        return novelty, s, dist, hs

    def edge_list(self) -> list[tuple[int, int, int]]:
        return sorted((i, j, a) for (i, j), a in self.edges.items())
