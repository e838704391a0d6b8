"""Speed of habsom's Grow When Required network, against the obvious NumPy version, in one run.

Run: ``.venv/bin/python -m benchmarks.bench_gwr``. A network of 100 nodes on 16 inputs (full:
``max_nodes=100``, grown first) learns a stream of scans: uniform random scans (the hardest
case for the GWR: every node has about 25 edges) and the UCI robot's real sonars resampled onto
16 inputs. The baseline is the obvious per-step NumPy implementation of the same algorithm
(docs/gwr.md), vectorised over nodes within each step, run from the same network on the same
scans. Prints a Markdown table of medians over interleaved rounds and the targets:

* learning ``process`` >= 50x the obvious NumPy step;
* learning ``process`` >= 200,000 scans/s.

Absolute rates on a shared machine lie; the ratio, taken in the same run, is what counts.
Neither side calls BLAS (no matrix products), so there are no BLAS threads to pin.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from any folder
from benchmarks._timing import Case, measure, table
from habsom.models.gwr import CapacityWarning, GrowingNoveltyFilter


class NumpyGWR:
    """The obvious per-step NumPy GWR: node arrays, an age matrix, masks (the baseline)."""

    def __init__(self, g: GrowingNoveltyFilter) -> None:
        p = g.params
        M = p.max_nodes
        self.p = p
        self.W = np.zeros((M, g.dim))
        self.h = np.full(M, p.y0)
        self.alive = np.zeros(M, dtype=bool)
        self.age = np.full((M, M), -1, dtype=np.int64)
        ids = g.node_ids
        self.W[ids] = g.weights
        self.h[ids] = g.efficacy
        self.alive[ids] = True
        for i, j, a in g.edges:
            self.age[i, j] = self.age[j, i] = a
        self.a_t = float(g.activity_threshold or 0.0)

    def step(self, x: NDArray[np.float64], forget: bool = True) -> float:
        p = self.p
        d = np.where(self.alive, ((self.W - x) ** 2).sum(axis=1), np.inf)
        s, t = np.argsort(d, kind="stable")[:2]
        dist = float(np.sqrt(d[s]))
        novelty = float(self.h[s])
        self.age[s, t] = self.age[t, s] = 0
        free = np.flatnonzero(~self.alive)
        if np.exp(-dist) < self.a_t and self.h[s] < p.firing_threshold and free.size:
            r = free[0]
            self.W[r] = (self.W[s] + x) / 2.0
            self.h[r] = p.y0
            self.alive[r] = True
            self.age[r, [s, t]] = self.age[[s, t], r] = 0
            self.age[s, t] = self.age[t, s] = -1
        else:
            nb = self.age[s] >= 0
            self.W[s] += p.eps_winner * self.h[s] * (x - self.W[s])
            self.W[nb] += (p.eps_neighbour * self.h[nb])[:, None] * (x - self.W[nb])
        nb = self.age[s] >= 0
        self.age[s, nb] += 1
        self.age[nb, s] = self.age[s, nb]
        tau = np.full(self.h.shape, p.tau_recover)
        stim = np.zeros(self.h.shape)
        tau[nb], stim[nb] = p.tau_neighbour, 1.0
        tau[s], stim[s] = p.tau_winner, 1.0
        touched = nb.copy()
        touched[s] = True
        new = self.h + (p.alpha * (p.y0 - self.h) - stim) / tau
        self.h = np.where(touched | (forget & self.alive), new, self.h)
        old = nb & (self.age[s] > p.max_age)
        self.age[s, old] = self.age[old, s] = -1
        lonely = self.alive & ((self.age >= 0).sum(axis=1) == 0)
        self.alive &= ~lonely
        self.h[lonely] = p.y0
        return novelty


def uci16() -> NDArray[np.float64]:
    """The UCI wall-following robot's 24 real sonars, resampled by angle onto 16."""
    from pathlib import Path

    from habsom.io import read_log
    from habsom.io.prepare import to_inputs

    path = Path(__file__).resolve().parents[1] / "data/uci-wall-following/sensor_readings_24.data"
    return to_inputs(read_log(path, "uci"), max_range=4.0, ring=16)


def cases(
    label: str, X: NDArray[np.float64], grow: NDArray[np.float64]
) -> tuple[list[Case], dict[str, object]]:
    """Both implementations learning ``X`` from the same network, grown full on ``grow``."""
    n = len(X)
    grown = GrowingNoveltyFilter(16, seed=0, max_nodes=100, firing_threshold=0.3)
    grown.process(grow)
    info: dict[str, object] = {
        "nodes": grown.n_nodes,
        "mean degree": round(2 * len(grown.edges) / grown.n_nodes, 1),
    }
    g_proc, g_step = grown.copy(), grown.copy()
    base = NumpyGWR(grown)
    m = max(n // 50, 200)
    out: list[Case] = [
        (f"{label}: habsom GWR process (learning)", lambda: g_proc.process(X), n),
        (f"{label}: habsom GWR step (streaming)", lambda: [g_step.step(x) for x in X], n),
        (f"{label}: obvious NumPy GWR step", lambda: [base.step(x) for x in X[:m]], m),
    ]
    # The two implementations agree on the same stream (a sanity check, not a timing).
    check, ref = grown.copy(), NumpyGWR(grown)
    got = check.process(X[:500])
    want = np.array([ref.step(x) for x in X[:500]])
    info["max |novelty difference| vs NumPy over 500 scans"] = float(np.abs(got - want).max())
    return out, info


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20_000, help="scans per round")
    ap.add_argument("--rounds", type=int, default=7)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    real = uci16()
    streams = {
        "uniform": (rng.random((args.n, 16)), rng.random((5000, 16))),
        "UCI sonars": (np.resize(real, (args.n, 16)), real),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CapacityWarning)
        all_cases: list[Case] = []
        infos = {}
        for label, (X, grow) in streams.items():
            cs, infos[label] = cases(label, X, grow)
            all_cases += cs
        rates = measure(all_cases, rounds=args.rounds)
    print("## GWR, 100 nodes (full), 16 inputs, learning (medians of interleaved rounds)\n")
    print(
        "Streams: `uniform`, uniform random scans (the hardest case: about 25 edges a node); "
        "`UCI sonars`, the UCI wall-following robot's real sonars resampled onto 16.\n"
    )
    for label, info in infos.items():
        print(f"- {label}: " + ", ".join(f"{k} {v}" for k, v in info.items()))
    print()
    print(table(rates, "uniform: obvious NumPy GWR step"))
    print("\n## Targets\n")
    print("| stream | learning process / obvious NumPy step (50x) | learning scans/s (200,000) |")
    print("|---|---:|---:|")
    for label in streams:
        learn = rates[f"{label}: habsom GWR process (learning)"]
        npy = rates[f"{label}: obvious NumPy GWR step"]
        print(
            f"| {label} | {learn / npy:.0f}x ({'met' if learn / npy >= 50 else 'not met'}) | "
            f"{learn:,.0f} ({'met' if learn >= 200_000 else 'not met'}) |"
        )


if __name__ == "__main__":
    main()
