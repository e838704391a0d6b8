"""What a run returns: one record per presentation (:class:`Scored`), a whole log's results
(:class:`ScoreResult`: its block), and what a run that wrote its outputs did
(:class:`ScoreSummary`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NoveltyModel
from habsom.sinks.base import Block

if TYPE_CHECKING:
    from habsom.core.place import PlaceMemory

__all__ = ["ScoreResult", "ScoreSummary", "Scored"]


@dataclass(frozen=True)
class Scored:
    """The model's answer to one presentation, of a stream or of a live run.

    Attributes
    ----------
    novelty : float
    winner : int
        The best-matching unit.
    inputs : ndarray of float64, shape (dim,)
        What the model saw.
    index : int
        The scan the presentation was made at (counted from 0, since the stream started).
    stamp_ns : int, optional
        The scan's time.
    distance_m : float, optional
        Path length at that scan.
    winner_distance : float, optional
        ``|x - w_c|``, the inputs' distance to the winner, where the model reports it.
    novel : bool
        ``novelty >= threshold`` (the configuration's).
    recv_ns : int, optional
        When the message that made it was received (``time.monotonic_ns()``), if known.
    efficacy : float, optional
        ``y_c``, the winner's efficacy before the update, where the model reports it.
    scan_novelty, place_novelty : float, optional
        The model's own readout and the novelty at this place, where the run reads novelty
        at this place too (:mod:`habsom.pipeline.place`; ``novelty`` is their combination).

    These are the output columns (:data:`habsom.sinks.base.COLUMNS`) of one presentation.
    """

    novelty: float
    winner: int
    inputs: NDArray[np.float64]
    index: int
    stamp_ns: int | None
    distance_m: float | None
    winner_distance: float | None = None
    novel: bool = False
    recv_ns: int | None = None
    efficacy: float | None = None
    scan_novelty: float | None = None
    place_novelty: float | None = None


@dataclass(kw_only=True)
class ScoreResult(Block):
    """Novelty of every presented scan of one log, with what a user needs beside it.

    The results are one :class:`~habsom.sinks.base.Block`, the whole log's (its arrays
    ``novelty``, ``winners``, ``inputs``, ``stamp_ns``, ``distance_m``, ``winner_distance``
    and ``efficacy``, one entry per presented scan); beside them:

    Attributes
    ----------
    n_scans : int
        Scans in the log (before presentation).
    place : PlaceMemory, optional
        The place memory after the run, where the run reads novelty at this place.
    changes : dict of str to float
        The time constants set, converted to presentations.
    notes : list of str
        What the reader had to assume or repair.
    model : NoveltyModel
        The model after the run.
    """

    n_scans: int
    model: NoveltyModel
    changes: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    place: PlaceMemory | None = None


@dataclass
class ScoreSummary:
    """What a run that wrote its outputs did (the arrays are in its output files).

    Attributes
    ----------
    n_presented : int
        Presentations scored.
    n_scans : int
        Scans in the log.
    model : NoveltyModel
        The model after the run.
    changes : dict of str to float
        The time constants set, converted to presentations.
    notes : list of str
        What the reader had to assume or repair.
    streamed : bool
        Whether the log was read in blocks (else whole).
    place : PlaceMemory, optional
        The place memory after the run, where the run reads novelty at this place.
    """

    n_presented: int
    n_scans: int
    model: NoveltyModel
    changes: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    streamed: bool = False
    place: PlaceMemory | None = None
