"""The place memory's compiled loop: read every scan's place readouts, then habituate.

The memory (:mod:`habsom.core.place`) decides in Python, from the place keys alone, which
place slots each scan reads (``here``) and which one it stimulates (``upd``, ``-1`` for a
scan that does not learn; ``fresh`` where the slot was just given to a new place and starts
at rest). This loop then runs the scans in order, so that each reads the efficacies as every
earlier scan left them:

* ``novelty[t]``: the smallest :func:`~habsom.core.readout.efficacy_novelty` of the winner's
  synapse over the slots in ``here[t, :n_here[t]]`` (1 where there is none: a place never
  visited is fully novel);
* ``familiar[t]``: the same of the place's most habituated synapse, any unit;
* then, for a learning scan whose winner is stimulated (``stim[t]``, planned by the memory:
  every learning scan, or per visit the first win of each unit), one
  :func:`~habsom.core.habituation.habituate` step of the row ``y[upd[t]]``: the winner
  stimulated (``S = 1``, ``tau_winner``), with ``forget`` and ``rec[t]`` (every learning
  scan, or per visit its first) every other unit of that place recovering
  (``tau_recover``), no neighbours.

The smallest efficacy novelty of a row is the novelty of its smallest efficacy (the map is
monotone), which is how ``familiar`` is computed.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from habsom.core.habituation import habituate
from habsom.core.readout import efficacy_novelty

__all__ = ["run_places"]


@njit(cache=True, nogil=True, error_model="numpy")
def run_places(
    y: np.ndarray,
    winners: np.ndarray,
    here: np.ndarray,
    n_here: np.ndarray,
    upd: np.ndarray,
    fresh: np.ndarray,
    stim: np.ndarray,
    rec: np.ndarray,
    forget: bool,
    hab: np.ndarray,
    novelty: np.ndarray,
    familiar: np.ndarray,
) -> None:
    """Run ``len(winners)`` scans in order (module docstring).

    ``hab`` is ``[alpha, y0, tau_winner, tau_recover]``; ``y`` is ``(places, units)``,
    C-contiguous, changed in place.
    """
    alpha, y0, tau_w, tau_r = hab[0], hab[1], hab[2], hab[3]
    floor = y0 - 1.0 / alpha
    no_idx = np.empty(0, np.int64)
    no_s = np.empty(0)
    scratch = np.empty(1)
    n_units = y.shape[1]
    for t in range(winners.shape[0]):
        w = winners[t]
        nov = 1.0
        low = y0
        for k in range(n_here[t]):
            row = y[here[t, k]]
            e = efficacy_novelty(row[w], y0, floor)
            if e < nov:
                nov = e
            for u in range(n_units):
                if row[u] < low:
                    low = row[u]
        novelty[t] = nov
        familiar[t] = efficacy_novelty(low, y0, floor) if n_here[t] > 0 else 1.0
        s = upd[t]
        if s >= 0:
            row = y[s]
            if fresh[t]:
                row[:] = y0
            if stim[t]:
                f = forget and rec[t]
                habituate(row, w, 1.0, no_idx, no_s, 0, tau_w, tau_w, tau_r, alpha, y0, f, scratch)
