"""A model and its place memory, read together: novelty at this place beside the scan's.

:class:`PlaceNovelty` pairs any registry model with a :class:`~habsom.core.place.PlaceMemory`
of its units. Per scan it asks the model for its trace (the scan readout and the winner,
read before the update), then the memory for the place readouts of that winner at the
scan's place key, and combines them (:data:`COMBINATIONS`, with ``s`` the model's novelty,
``p`` the place memory's ``smoothed`` place readout, ``q`` its ``missing`` readout and ``w``
the ``weight``, :data:`PLACE_WEIGHT` by default, all read before any update):

``"noisy-or"`` (the default)
    ``1 - (1 - s)(1 - w p)``: novel when the scan is unlike anything seen *or* its winner is
    not what wins here; ``w`` just below 1 keeps the scan readout's order among the scans
    whose winner is new here;
``"max"``
    ``max(s, p)``;
``"missing"``
    ``1 - (1 - s)(1 - w q)``: something well known here did not win;
``"place"``
    ``p`` alone.

The scan readout is meant to lie in ``[0, 1]`` (the ``mismatch``, ``combined`` and range
readouts; the paper's ``efficacy`` readout lies in ``[y0 - 1/alpha, y0]``).

Without place keys (``places=None``: no odometry) the readout is the scan readout: the
result says so (:attr:`PlaceScore.fallback`) and the first such call of a
:class:`PlaceNovelty` warns (:class:`PlaceFallbackWarning`), once.

State files: :meth:`PlaceNovelty.save` writes the model's state and the memory's place
section in one file (:func:`habsom.state.save_state` with ``place=``); :meth:`PlaceNovelty.load`
reads both back, a corrupt or hostile place section refused with
:class:`~habsom.core.place.PlaceStateError` before anything is built.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core.place import PlaceMemory, PlaceStateError, PlaceTrace, unit_count
from habsom.core.protocol import NoveltyModel
from habsom.errors import ParameterError

__all__ = [
    "COMBINATIONS",
    "PLACE_PRESET",
    "PLACE_WEIGHT",
    "PlaceFallbackWarning",
    "PlaceNovelty",
    "PlaceScore",
    "combine",
]

Combination = Literal["noisy-or", "max", "missing", "place"]
COMBINATIONS: tuple[Combination, ...] = ("noisy-or", "max", "missing", "place")


#: The place readout's weight in the ``"noisy-or"`` and ``"missing"`` combinations.
PLACE_WEIGHT = 0.95

#: The place-aware default configuration: the detection preset's model and readout
#: (``gwr``, ``range``) with a GWR that inserts nodes more readily, so that its winners tell
#: more situations apart (a door seen open and seen closed win different nodes), and the
#: place readout combined by ``"noisy-or"``.
PLACE_PRESET: dict[str, Any] = {
    "model": "gwr",
    "novelty": "range",
    "activity_threshold": 0.99,
    "firing_threshold": 0.9,
}


class PlaceFallbackWarning(UserWarning):
    """Scans were scored without place keys: the readout is the scan readout alone."""


@dataclass(frozen=True)
class PlaceScore:
    """Each scan of a batch: the combined novelty and its parts, read before any update.

    Attributes
    ----------
    novelty : ndarray of float64, shape (n,)
        The combined readout (the scan readout where :attr:`fallback`).
    scan : ndarray of float64, shape (n,)
        The model's own readout.
    winners : ndarray of int64, shape (n,)
    place : PlaceTrace or None
        The place readouts; ``None`` where :attr:`fallback`.
    fallback : bool
        No place keys were given: :attr:`novelty` is the scan readout.
    """

    novelty: NDArray[np.float64]
    scan: NDArray[np.float64]
    winners: NDArray[np.int64]
    place: PlaceTrace | None
    fallback: bool


def combine(
    how: str, scan: NDArray[np.float64], place: PlaceTrace, weight: float = 0.95
) -> NDArray[np.float64]:
    """The combined readout ``how`` (module docstring) of the scan and place readouts."""
    if how == "noisy-or":
        out = 1.0 - (1.0 - scan) * (1.0 - weight * place.smoothed)
    elif how == "max":
        out = np.maximum(scan, place.smoothed)
    elif how == "missing":
        out = 1.0 - (1.0 - scan) * (1.0 - weight * place.missing)
    elif how == "place":
        out = place.smoothed.copy()
    else:
        raise ParameterError(f"combine={how!r} must be one of {', '.join(COMBINATIONS)}")
    return np.asarray(out, dtype=np.float64)


class PlaceNovelty:
    """A model with a place memory of its units (module docstring).

    Parameters
    ----------
    model : NoveltyModel
        Any registry model.
    memory : PlaceMemory, optional
        Its place memory; a fresh one of ``place_params`` when omitted.
    combine : {"noisy-or", "max", "missing", "place"}, default="noisy-or"
    weight : float, default=PLACE_WEIGHT
        The place readout's weight ``w`` in ``[0, 1]``.
    **place_params
        :class:`~habsom.core.place.PlaceParams` of a fresh memory.
    """

    def __init__(
        self,
        model: NoveltyModel,
        memory: PlaceMemory | None = None,
        *,
        combine: str = "noisy-or",
        weight: float = PLACE_WEIGHT,
        **place_params: Any,
    ) -> None:
        if combine not in COMBINATIONS:
            raise ParameterError(f"combine={combine!r} must be one of {', '.join(COMBINATIONS)}")
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not 0 <= weight <= 1:
            raise ParameterError(f"weight={weight!r} must lie in [0, 1]")
        self.weight = float(weight)
        if memory is None:
            memory = PlaceMemory.for_model(model, **place_params)
        elif place_params:
            raise ParameterError("give a memory or its parameters, not both")
        if memory.n_units != unit_count(model):
            raise ParameterError(
                f"the place memory has {memory.n_units} units, the model {unit_count(model)}"
            )
        self.model, self.memory, self.combine = model, memory, combine
        self._warned = False

    def trace(
        self,
        X: ArrayLike,
        places: ArrayLike | None = None,
        *,
        learn: bool = True,
        forget: bool = True,
    ) -> PlaceScore:
        """A batch in order: each scan read (model, then place), then learned by both.

        ``places``: one key a scan (:meth:`PlaceMemory.check_places`), or ``None`` (the scan
        readout alone, :attr:`PlaceScore.fallback`). Bad keys are refused before the model
        or the memory changes.
        """
        if places is None:
            return self._fallback(self.model.trace(X, learn=learn, forget=forget))
        Xc = self.model.check_batch(X)
        keys = self.memory.check_places(places, len(Xc))
        tr = self.model.trace(Xc, learn=learn, forget=forget)
        pt = self.memory.process(tr.winners, keys, learn=learn, forget=forget)
        out = combine(self.combine, tr.novelty, pt, self.weight)
        return PlaceScore(out, tr.novelty, tr.winners, pt, False)

    def _fallback(self, tr: Any) -> PlaceScore:
        if not self._warned:
            warnings.warn(
                "scored without place keys (no odometry): the novelty is the scan readout alone",
                PlaceFallbackWarning,
                stacklevel=3,
            )
            self._warned = True
        return PlaceScore(tr.novelty, tr.novelty, tr.winners, None, True)

    def step(
        self,
        x: ArrayLike,
        place: ArrayLike | None = None,
        *,
        learn: bool = True,
        forget: bool = True,
    ) -> float:
        """One scan's combined novelty, read before the update."""
        keys = None if place is None else np.asarray(place, dtype=np.float64)[None]
        return float(self.trace(np.asarray(x)[None], keys, learn=learn, forget=forget).novelty[0])

    def process(
        self,
        X: ArrayLike,
        places: ArrayLike | None = None,
        *,
        learn: bool = True,
        forget: bool = True,
    ) -> NDArray[np.float64]:
        """:meth:`trace`'s combined novelty: bit for bit a loop of :meth:`step`."""
        return self.trace(X, places, learn=learn, forget=forget).novelty

    def score(self, X: ArrayLike, places: ArrayLike | None = None) -> NDArray[np.float64]:
        """Combined novelty of each row; nothing changes."""
        return self.trace(X, places, learn=False).novelty

    def fit(self, X: ArrayLike, places: ArrayLike, *, forget: bool = False) -> None:
        """Learn a learning phase: the model learns ``X``, then the memory learns the
        winners that the model, as learned, gives each scan of ``X`` at its place (the
        winners of a model still learning move; those of the learned model are the ones
        its test scans will get)."""
        Xc = self.model.check_batch(X)
        keys = self.memory.check_places(places, len(Xc))
        self.model.process(Xc, learn=True, forget=forget)
        winners = self.model.trace(Xc, learn=False).winners
        self.memory.process(winners, keys, learn=True, forget=forget)

    # ------------------------------------------------------------------ state
    def save(self, path: str | os.PathLike[str]) -> None:
        """The model and its place section in one state file, atomically."""
        from habsom.state import save_state

        save_state(path, self.model, place=self.memory)

    @classmethod
    def load(
        cls,
        path: str | os.PathLike[str],
        *,
        combine: str = "noisy-or",
        weight: float = PLACE_WEIGHT,
    ) -> PlaceNovelty:
        """A model and its place memory from a state file written by :meth:`save`;
        :class:`~habsom.errors.StateFileError` for a bad model part,
        :class:`~habsom.core.place.PlaceStateError` for a bad or missing place section."""
        from habsom.state import load_place, load_state

        memory = load_place(path)
        if memory is None:
            raise PlaceStateError(f"{path}: holds no place memory")
        model = load_state(path)
        if memory.n_units != unit_count(model):
            raise PlaceStateError(
                f"{path}: the place memory has {memory.n_units} units, the model "
                f"{unit_count(model)}"
            )
        return cls(model, memory, combine=combine, weight=weight)
