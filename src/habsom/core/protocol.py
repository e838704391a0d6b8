"""The model protocols: what every habsom model offers, whatever its topology.

A model maps each input scan to a novelty in ``[0, 1]``-ish units (higher is more novel),
learning online. The contract is a few small protocols (River's ``AnomalyDetector`` is the
pattern) rather than one fat one:

- :class:`OnlineModel`: learn and score (``step``, ``process``, ``trace``, ``score``);
- :class:`Tunable`: the parameter table, ``with_params``, ``copy``, ``test_params``;
- :class:`Persistable`: the state file (``state_arrays``, ``state_meta``, ``from_state``);
- :class:`NoveltyModel`: all three, what the registry's models are (the conformance suite
  in ``tests/models`` checks every one);
- optional: :class:`HasPicture` (``show-map`` and the browser view) and
  :class:`Neighbourhood` (a radius the experiments' schedule changes).

Nothing outside a model's folder asks for its name to decide what to do: it asks whether the
model has the protocol.

State files: a model is written as named float/int arrays plus a JSON-able metadata dict
(``state_arrays`` / ``state_meta``) and rebuilt by ``from_state``; :mod:`habsom.state`
owns the file format and tags each file with the model's ``name``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from habsom.core.params import Table
    from habsom.core.picture import MapLayout

__all__ = [
    "NOVELTY_READOUTS",
    "HasPicture",
    "Neighbourhood",
    "NoveltyModel",
    "NoveltyReadout",
    "OnlineModel",
    "Persistable",
    "Trace",
    "Tunable",
]

#: How a model turns its state into a novelty:
#: ``"efficacy"``: the winner's habituation (the paper's readout);
#: ``"mismatch"``: ``1 - exp(-|x - w_c| / scale)``, how badly the best unit matches;
#: ``"combined"``: novel when unmatched *or* not yet habituated,
#: ``1 - (1 - mismatch) * (1 - efficacy_novelty)`` with efficacy scaled to ``[0, 1]``;
#: the range-aware residual readouts (inputs are inverted ranges, 1 = near), from the
#: scan's residual to its winner split per input into a nearer part ``max(x - w, 0)`` and a
#: farther part ``max(w - x, 0)``, each scaled by a learned per-input scale:
#: ``"nearer"``: something appeared (readings shortened); ``"farther"``: something went away
#: (readings lengthened); ``"range"``: the larger of the two sides; ``"range-combined"``:
#: ``"range"`` combined with the habituation as ``"combined"`` combines the mismatch.
NoveltyReadout = Literal[
    "efficacy", "mismatch", "combined", "nearer", "farther", "range", "range-combined"
]
NOVELTY_READOUTS: tuple[NoveltyReadout, ...] = (
    "efficacy",
    "mismatch",
    "combined",
    "nearer",
    "farther",
    "range",
    "range-combined",
)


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
class OnlineModel(Protocol):
    """The core of every model (River's ``AnomalyDetector``): learn and score, scan by scan
    or batch by batch.

    ``step`` and ``process`` learn (unless ``learn=False``); ``score`` and ``trace`` with
    ``learn=False`` never change anything. ``process`` gives bit for bit the numbers of a
    ``step`` loop; a malformed input is refused (``InputError``) before anything changes.
    A model may take ``process`` and ``trace`` from :class:`~habsom.core.batch.BatchModel`,
    which makes both from one batch hook.
    """

    #: Registry name, also written into state files.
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


@runtime_checkable
class Tunable(Protocol):
    """A model whose hyper-parameters are declared in a table and can change on a copy."""

    #: Every keyword the constructor takes beside ``dim`` and ``seed``
    #: (:mod:`habsom.core.params`): validation, the CLI's ``--param``, the adapters and
    #: the docs' tables read it.
    PARAMS: ClassVar[Table]

    @classmethod
    def test_params(cls) -> list[dict[str, Any]]:
        """Small configurations (constructor keywords) the conformance suite runs."""
        ...

    def with_params(self, **changes: Any) -> NoveltyModel:
        """A copy, state included, with some hyper-parameters changed."""
        ...

    def copy(self) -> NoveltyModel:
        """An independent copy, state included."""
        ...

    def reset_habituation(self) -> None:
        """Every efficacy back to its resting value; weights (and topology) kept."""
        ...


@runtime_checkable
class Persistable(Protocol):
    """A model that is written to a state file and read back (:mod:`habsom.state`)."""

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


@runtime_checkable
class NoveltyModel(OnlineModel, Tunable, Persistable, Protocol):
    """What a registered model is: an online model, tunable and persistable.

    The optional protocols below add what some models have (a picture, a neighbourhood).
    """


@runtime_checkable
class HasPicture(Protocol):
    """A model that can be drawn (``habsom show-map``) and shown live (the browser view)."""

    def map_layout(self, winners: NDArray[np.int64] | None = None) -> MapLayout:
        """The numbers its picture shows (``winners``: of a log, for the hit counts)."""
        ...

    def draw_map(self, plt: Any, layout: MapLayout) -> Any:
        """A matplotlib figure of ``layout`` (``plt``: :mod:`matplotlib.pyplot`)."""
        ...

    def view_header(self) -> dict[str, Any]:
        """The map's kind and size, for the browser view's header."""
        ...

    def view_frame(self) -> dict[str, Any]:
        """The map now, as the browser view draws it (JSON-able)."""
        ...


@runtime_checkable
class Neighbourhood(Protocol):
    """A model whose learning neighbourhood has a radius (the experiments' schedule sets it
    through ``with_params(radius=...)``)."""

    @property
    def radius(self) -> int:
        """The neighbourhood radius now."""
        ...
