"""One-off study: does a lower neighbour learning rate let the closed door be forgotten?

Runs ``eta-nb+per-metre`` (neighbours learn at eta/5, forgetting per metre) in the shipped
corridors and with the unique door (``src/habsom/experiments/environments/``), 20 seeds, and
prints the Experiment 2a door claims and the winner-level rehearsal share. Not part of the
default ``habsom reproduce``; quoted in docs/reproduction.md.

Run: ``.venv/bin/python scripts/rehearsal_eta_nb.py`` (about 35 s on 2 cores).
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np

from habsom.experiments import variants as V
from habsom.experiments.claims import evaluate
from habsom.experiments.evidence import closed_door_shared
from habsom.experiments.protocol import SeedResult, run_seed
from habsom.experiments.trials import sim_source

CONFIGS = {
    "eta-nb+per-metre": V.combine(V.CANDIDATES["eta-nb"], V.CANDIDATES["per-metre"]),
    "eta-nb+per-metre+unique-door": V.combine(
        V.CANDIDATES["eta-nb"], V.CANDIDATES["per-metre"], V.UNIQUE_DOOR
    ),
}


def job(seed: int) -> list[SeedResult]:
    """Every configuration of one seed, on the same passes."""
    return run_seed(seed, sim_source, list(CONFIGS.values()))


def main(seeds: int = 20) -> None:
    with ProcessPoolExecutor(2) as pool:
        per_seed = list(pool.map(job, range(seeds)))
    for i, name in enumerate(CONFIGS):
        rs = [p[i] for p in per_seed]
        for c in evaluate(rs):
            if c.id.startswith("e2-door"):
                m = c.measured
                print(
                    f"{name:30s} {c.id:26s} {'pass' if c.passed else 'fail'} "
                    f"{c.fraction_of_seeds:4.0%}  mean {m['first']:.3f} -> {m['last']:.3f}  "
                    f"peak {m['peak_first']:.3f} -> {m['peak_last']:.3f}"
                )
        share = float(np.median([closed_door_shared(r) for r in rs]))
        print(f"{name:30s} rehearsal share (winner level) {share:.3f}")


if __name__ == "__main__":
    main()
