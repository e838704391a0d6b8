"""The novelty-model protocol: what every habsom model offers, whatever its topology.

A model maps each input scan to a novelty in ``[0, 1]``-ish units (higher is more novel),
learning online. The protocol is deliberately small (River's ``AnomalyDetector`` is the
pattern): anything that satisfies it can be scored by the CLI, the experiments, the
adapters and the pipeline, and saved to a state file.

State files: a model is written as named float/int arrays plus a JSON-able metadata dict
(``state_arrays`` / ``state_meta``) and rebuilt by ``from_state``; :mod:`habsom.state`
owns the file format and tags each file with the model's ``name``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["NOVELTY_READOUTS", "NoveltyModel", "NoveltyReadout", "Trace"]

#: How a model turns its state into a novelty:
#: ``"efficacy"``: the winner's habituation (the paper's readout);
#: ``"mismatch"``: ``1 - exp(-|x - w_c| / scale)``, how badly the best unit matches;
#: ``"combined"``: novel when unmatched *or* not yet habituated,
#: ``1 - (1 - mismatch) * (1 - efficacy_novelty)`` with efficacy scaled to ``[0, 1]``.
NoveltyReadout = Literal["efficacy", "mismatch", "combined"]
NOVELTY_READOUTS: tuple[NoveltyReadout, ...] = ("efficacy", "mismatch", "combined")


@dataclass(frozen=True)
class Trace:
    """Everything a model measured for each scan of a batch, read before any update.

    Attributes
    ----------
    novelty : ndarray of float64, shape (n,)
        The model's novelty under its chosen readout.
    winners : ndarray of int64, shape (n,)
        The best-matching unit or node (stable id).
    distance : ndarray of float64, shape (n,)
        Euclidean distance ``|x - w_c|`` to the winner.
    efficacy : ndarray of float64, shape (n,)
        The winner's efficacy (habituation) before the update.
    """

    novelty: NDArray[np.float64]
    winners: NDArray[np.int64]
    distance: NDArray[np.float64]
    efficacy: NDArray[np.float64]


@runtime_checkable
class NoveltyModel(Protocol):
    """The protocol every novelty model satisfies.

    ``step`` and ``process`` learn (unless ``learn=False``); ``score`` and ``trace`` with
    ``learn=False`` never change anything. ``process`` gives bit for bit the numbers of a
    ``step`` loop.
    """

    #: Registry name, also written into state files ("som", "gwr").
    name: ClassVar[str]
    dim: int
    n_learned: int

    @property
    def last_winner(self) -> int | None:
        """The last step's winner (unit or node id), ``None`` before any step."""
        ...

    def check_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` as a valid float64 batch of shape ``(n, dim)``, else an ``InputError``."""
        ...

    def with_params(self, **changes: Any) -> NoveltyModel:
        """A copy, state included, with some hyper-parameters changed."""
        ...

    def step(self, x: ArrayLike, *, learn: bool = True, forget: bool = True) -> float:
        """Present one scan; its novelty, read before any update."""
        ...

    def process(
        self,
        X: ArrayLike,
        *,
        learn: bool = True,
        forget: bool = True,
        return_winners: bool = False,
    ) -> Any:
        """A whole batch in order: novelty (and winners with ``return_winners=True``)."""
        ...

    def trace(self, X: ArrayLike, *, learn: bool = True, forget: bool = True) -> Trace:
        """As :meth:`process`, with the winner's distance and efficacy beside the novelty."""
        ...

    def score(self, X: ArrayLike) -> NDArray[np.float64]:
        """Novelty of each row without any update (the model is unchanged)."""
        ...

    def copy(self) -> NoveltyModel:
        """An independent copy, state included."""
        ...

    def reset_habituation(self) -> None:
        """Every efficacy back to its resting value; weights (and topology) kept."""
        ...

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole state to one file, atomically (see :mod:`habsom.state`)."""
        ...

    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """The state's arrays, by name (what the state file stores)."""
        ...

    def state_meta(self) -> dict[str, Any]:
        """The state's JSON-able metadata: sizes, parameters, counters."""
        ...

    @classmethod
    def from_state(cls, meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> NoveltyModel:
        """Rebuild a model from :meth:`state_meta` and :meth:`state_arrays`; ``ValueError``
        naming the problem when they are inconsistent."""
        ...
