"""A plain-Python place memory: the reference the compiled one must match bit for bit.

Dicts of lists, one scan at a time, written from the description in
:mod:`habsom.core.place` (only Stanley's step itself, :func:`stanley_step`, and the
automatic tolerance's formula are shared).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from habsom.core.habituation import stanley_step
from habsom.core.place import PlaceParams, auto_tolerance


def _e(y: float, y0: float, floor: float) -> float:
    v = (y - floor) / (y0 - floor)
    return 0.0 if v < 0.0 else 1.0 if v > 1.0 else v


class RefPlace:
    """The reference memory (same constructor as :class:`~habsom.core.place.PlaceMemory`)."""

    def __init__(self, n_units: int, **params: Any) -> None:
        self.p = PlaceParams(**params)
        self.n_units = n_units
        self.max_places = self.p.budget // n_units
        self.rows: dict[tuple[int, ...], list[float]] = {}  # insertion order = learning order
        self.tol: float | None = None if self.p.tolerance == "auto" else float(self.p.tolerance)
        self.held: list[tuple[int, list[float], bool]] = []
        self.ring: list[float] = []
        self.last: list[float] | None = None

    def bin(self, key: list[float]) -> tuple[int, ...]:
        assert self.tol is not None
        if len(key) == 1:
            return (math.floor(key[0] / self.tol),)
        nh = max(1, math.floor(2 * math.pi / self.p.heading_tolerance))
        width = 2 * math.pi / nh
        h = math.floor((key[2] % (2 * math.pi)) / width) % nh
        return (math.floor(key[0] / self.tol), math.floor(key[1] / self.tol), h)

    def near(self, b: tuple[int, ...]) -> list[tuple[int, ...]]:
        if len(b) == 1:
            return [(b[0] + d,) for d in (-1, 0, 1)]
        nh = max(1, math.floor(2 * math.pi / self.p.heading_tolerance))
        hs = {(b[2] + d) % nh for d in (-1, 0, 1)}
        return [(b[0] + i, b[1] + j, h) for i in (-1, 0, 1) for j in (-1, 0, 1) for h in hs]

    def learn_at(self, w: int, key: list[float], forget: bool) -> None:
        p = self.p
        b = self.bin(key)
        if b in self.rows:
            row = self.rows.pop(b)
        else:
            if len(self.rows) >= self.max_places:
                del self.rows[next(iter(self.rows))]
            row = [p.y0] * self.n_units
        new = list(row)
        for u in range(self.n_units):
            if u == w:
                new[u] = stanley_step(row[u], 1.0, p.tau_winner, p.alpha, p.y0)
            elif forget:
                new[u] = stanley_step(row[u], 0.0, p.tau_recover, p.alpha, p.y0)
        self.rows[b] = new

    def read(self, w: int, key: list[float]) -> tuple[float, float]:
        if self.tol is None:
            return 1.0, 1.0
        p = self.p
        rows = [self.rows[b] for b in self.near(self.bin(key)) if b in self.rows]
        if not rows:
            return 1.0, 1.0
        nov = min(_e(r[w], p.y0, p.floor) for r in rows)
        fam = min(_e(v, p.y0, p.floor) for r in rows for v in r)
        return nov, fam

    def smooth(self, nov: float, key: list[float]) -> float:
        if self.last is not None and self.tol is not None:
            a, b = self.last, key
            d = [b[i] - a[i] for i in range(min(len(a), 2))]
            if math.sqrt(sum(v * v for v in d)) > 2 * self.tol:
                self.ring = []
        self.ring.append(nov)
        out = sum(self.ring) / len(self.ring)
        self.ring = self.ring[-(self.p.smooth - 1) :] if self.p.smooth > 1 else []
        self.last = key
        return out

    def step(self, w: int, key: list[float], learn: bool, forget: bool) -> tuple[float, ...]:
        nov, fam = self.read(w, key)
        if learn and self.tol is None:
            self.held.append((w, key, forget))
            sm = self.smooth(nov, key)
            if len(self.held) >= self.p.calibration:
                self.tol = auto_tolerance(np.array([k for _, k, _ in self.held]))
                for hw, hk, hf in self.held:
                    self.learn_at(hw, hk, hf)
                self.held = []
            return nov, fam, sm
        if learn:
            self.learn_at(w, key, forget)
        return nov, fam, self.smooth(nov, key)
