"""How much of a log the sensor saw at all, and what a frozen run's options mean.

A scan whose every input is 0 saw nothing within the range threshold (every beam at or
beyond ``max_range``, or no echo): all such scans are the same input, whatever the place.
A log made mostly of them (outdoors, a hall wider than the threshold) says little about
where the robot was, so a run says so in one line (:func:`out_of_range_line`).

A frozen run (``learn=False``) changes nothing in the model: the paper's efficacy readout
then reads each winner's efficacy as the state was saved. A state learned with forgetting
(the default) keeps the habituation of only the last scans of its log, so the efficacy no
longer says which places the model knows; a reference for environment-level novelty is
learned with ``forget=False`` (its weights are the same) or scored with the mismatch
readout (:func:`frozen_notes`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "OUT_OF_RANGE_WARN",
    "ZeroCount",
    "frozen_notes",
    "out_of_range_line",
    "out_of_range_share",
    "zero_rows",
]

#: Share of a log's scans with every input 0 from which a run warns.
OUT_OF_RANGE_WARN = 0.5


@njit(cache=True, nogil=True)
def _zero_rows(X: NDArray[np.float64]) -> int:
    """Rows of ``X`` whose every value is 0 (a row is left at its first other value)."""
    n = 0
    for i in range(X.shape[0]):
        zero = True
        for j in range(X.shape[1]):
            if X[i, j] != 0.0:
                zero = False
                break
        if zero:
            n += 1
    return n


def zero_rows(inputs: NDArray[np.float64]) -> int:
    """Rows of ``inputs`` (2-D) whose every value is 0."""
    X = np.asarray(inputs, dtype=np.float64)
    return int(_zero_rows(X)) if len(X) else 0


def out_of_range_share(inputs: NDArray[np.float64]) -> float:
    """The share of rows of ``inputs`` whose every value is 0 (0 for no rows).

    Examples
    --------
    >>> out_of_range_share(np.array([[0.0, 0.0], [0.0, 0.3], [0.0, 0.0], [1.0, 0.0]]))
    0.5
    """
    X = np.asarray(inputs)
    return zero_rows(X) / len(X) if len(X) else 0.0


class ZeroCount:
    """Scans seen and scans with every input 0, counted block by block."""

    def __init__(self) -> None:
        self.scans = 0
        self.zero = 0

    def add(self, inputs: NDArray[np.float64]) -> None:
        """Count one block of inputs."""
        self.scans += len(inputs)
        self.zero += zero_rows(inputs)

    @property
    def share(self) -> float:
        """Scans with every input 0, as a share of all (0 for none)."""
        return self.zero / self.scans if self.scans else 0.0


def out_of_range_line(
    name: str, share: float, max_range: float | None, *, limit: float = OUT_OF_RANGE_WARN
) -> str | None:
    """The one warning line for a log whose share of all-zero scans is above ``limit``,
    else ``None`` (``max_range``: the range threshold of a log of ranges, ``None`` for a log
    of inputs).

    Examples
    --------
    >>> out_of_range_line("yard.log", 0.58, 4.0)  # doctest: +NORMALIZE_WHITESPACE
    'warning: yard.log: 58% of its scans have every input 0 (nothing within 4 m): their
    novelty says nothing about the place; a larger --max-range-m sees more'
    >>> out_of_range_line("hall.log", 0.2, 4.0) is None
    True
    """
    if not share > limit:
        return None
    if max_range is None:
        return (
            f"warning: {name}: {share:.0%} of its scans have every input 0: their novelty "
            "says nothing about the place"
        )
    return (
        f"warning: {name}: {share:.0%} of its scans have every input 0 (nothing within "
        f"{max_range:g} m): their novelty says nothing about the place; a larger "
        "--max-range-m sees more"
    )


def frozen_notes(*, forget: bool, readout: str | None) -> list[str]:
    """What a frozen run (``learn=False``) says before it scores: that ``forget=False``
    changes nothing there, and what the efficacy readouts read."""
    notes = []
    if not forget:
        notes.append(
            "--no-forget changes nothing without learning (units recover only while a "
            "model learns): give it when the reference state is learned"
        )
    if readout in ("efficacy", "combined"):
        notes.append(
            f"frozen, the {readout} readout reads each winner's efficacy as the state was "
            "saved: a state learned with forgetting (the default) remembers the habituation "
            "of only its last scans; learn a reference with --no-forget, or score with "
            "--novelty mismatch"
        )
    return notes
