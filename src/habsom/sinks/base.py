"""What every output of a run is: a :class:`Sink` that takes :class:`Block` s of results.

One protocol for batch and live: ``habsom score`` writes a log's results in blocks (a whole
log is one block; a streamed CSV log one block per read), ``habsom live`` one result at a
time (a block of one). A sink is opened with the run's :class:`Schema` before its first
block, may look at every input before it is scored (:meth:`Sink.observe`: a live scan, a
transport's message), and is closed with the model at the end (:meth:`Sink.close`), or
aborted when the run fails (:meth:`Sink.abort`: a file output leaves its target as it was).

The output columns are declared once, in :data:`COLUMNS`, in the order every table writes
them: ``habsom score --out x.csv`` and ``habsom live --out x.csv`` write the same columns
(:meth:`Schema.columns`: those the results have; the place columns only where a run reads
novelty at this place, :mod:`habsom.pipeline.place`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from habsom import defaults

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.pipeline.record import Scored

__all__ = ["COLUMNS", "Block", "Schema", "Sink", "SinkBase"]

#: Every output column: name -> what it holds, in the order the tables write them. Every
#: readout is high when novel (the paper's efficacy too: a winner not yet habituated); the
#: novelty is made of the readout's parts ``winner_distance`` (the mismatch's) and
#: ``efficacy`` (the habituation's).
COLUMNS: dict[str, str] = {
    "time_s": "the presented scan's time (s)",
    "distance_m": "path length at the presented scan (m)",
    "novelty": "the model's novelty under its readout (high: novel)",
    "novel": "1 where the novelty is at or above the run's threshold, else 0",
    "winner": "the best-matching unit or node",
    "winner_distance": "|x - w_c|, the input's distance to the winner, before the update",
    "efficacy": "y_c, the winner's efficacy (habituation) before the update",
    "scan_novelty": "the model's own readout, where novelty is read at this place too",
    "place_novelty": "the novelty at this place (nan where the scan had no place key)",
}


@dataclass(frozen=True)
class Schema:
    """What a run's results hold, known before the first block.

    Attributes
    ----------
    has_time, has_distance : bool
        Whether the results carry times and path lengths.
    threshold : float
        Novelty flagged novel from here up.
    has_parts : bool
        Whether the results carry the readout's parts (``winner_distance``, ``efficacy``).
    has_place : bool
        Whether the results carry the place columns (``scan_novelty``, ``place_novelty``).
    """

    has_time: bool = True
    has_distance: bool = False
    threshold: float = defaults.THRESHOLD
    has_parts: bool = True
    has_place: bool = False

    def columns(self, layout: Sequence[str] = tuple(COLUMNS)) -> list[str]:
        """The columns of ``layout`` (default: every one, in order) these results have: a
        time, a distance, the readout's parts and the place columns only where the results
        carry them."""
        absent = {
            "time_s": not self.has_time,
            "distance_m": not self.has_distance,
            "winner_distance": not self.has_parts,
            "efficacy": not self.has_parts,
            "scan_novelty": not self.has_place,
            "place_novelty": not self.has_place,
        }
        return [c for c in layout if not absent.get(c, False)]


@dataclass
class Block:
    """Consecutive results of a run, as columns.

    Attributes
    ----------
    novelty : ndarray of float64, shape (n,)
    winners : ndarray of int64, shape (n,)
    inputs : ndarray of float64, shape (n, dim)
        What the model saw.
    stamp_ns : ndarray of int64, optional
    distance_m : ndarray of float64, optional
    winner_distance : ndarray of float64, optional
        ``|x - w_c|`` (NaN where the model did not report it).
    novel : ndarray of bool, optional
        ``novelty >= threshold``, the run's threshold (``None``: not flagged; see
        :meth:`flags`).
    records : sequence of Scored, optional
        The same results as records, where they were made one at a time (live).
    efficacy : ndarray of float64, optional
        The winner's efficacy before the update (NaN where the model did not report it).
    scan_novelty, place_novelty : ndarray of float64, optional
        The model's own readout and the novelty at this place, where the run reads novelty
        at this place too (``novelty`` is then their combination).
    """

    novelty: NDArray[np.float64]
    winners: NDArray[np.int64]
    inputs: NDArray[np.float64]
    stamp_ns: NDArray[np.int64] | None = None
    distance_m: NDArray[np.float64] | None = None
    winner_distance: NDArray[np.float64] | None = None
    novel: NDArray[np.bool_] | None = None
    records: Sequence[Scored] | None = None
    efficacy: NDArray[np.float64] | None = None
    scan_novelty: NDArray[np.float64] | None = None
    place_novelty: NDArray[np.float64] | None = None

    def __len__(self) -> int:
        return len(self.novelty)

    @classmethod
    def of(cls, result: Scored) -> Block:
        """A block of one result."""
        wd, eff = result.winner_distance, result.efficacy
        sn, pn = result.scan_novelty, result.place_novelty
        return cls(
            np.array([result.novelty]),
            np.array([result.winner], dtype=np.int64),
            result.inputs[None, :],
            None if result.stamp_ns is None else np.array([result.stamp_ns], dtype=np.int64),
            None if result.distance_m is None else np.array([result.distance_m]),
            None if wd is None else np.array([wd]),
            np.array([result.novel]),
            (result,),
            None if eff is None else np.array([eff]),
            None if sn is None else np.array([sn]),
            None if pn is None else np.array([pn]),
        )

    def flags(self, threshold: float) -> NDArray[np.bool_]:
        """Novel or not, per result."""
        if self.novel is not None:
            return self.novel
        out: NDArray[np.bool_] = self.novelty >= threshold
        return out

    def columns(self, names: Sequence[str], threshold: float) -> dict[str, NDArray[Any]]:
        """The columns ``names`` (from :data:`COLUMNS`) of these results."""
        out: dict[str, NDArray[Any]] = {}
        for name in names:
            if name == "time_s":
                assert self.stamp_ns is not None
                out[name] = self.stamp_ns.astype(np.float64) / 1e9
            elif name == "distance_m":
                assert self.distance_m is not None
                out[name] = self.distance_m
            elif name == "novelty":
                out[name] = self.novelty
            elif name == "winner":
                out[name] = self.winners
            elif name == "winner_distance":
                out[name] = self._part(self.winner_distance)
            elif name == "efficacy":
                out[name] = self._part(self.efficacy)
            elif name in ("scan_novelty", "place_novelty"):
                out[name] = self._part(getattr(self, name))
            elif name == "novel":
                out[name] = self.flags(threshold).astype(np.int64)
            else:
                raise KeyError(f"no output column {name!r}; known: {', '.join(COLUMNS)}")
        return out

    def _part(self, values: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """A part of the readout, NaN where the results do not carry it."""
        return np.full(len(self), np.nan) if values is None else values

    def rows(self) -> Iterator[Scored]:
        """The results one by one."""
        if self.records is not None:
            yield from self.records
            return
        from habsom.pipeline.record import Scored

        for i in range(len(self)):
            yield Scored(
                float(self.novelty[i]),
                int(self.winners[i]),
                self.inputs[i],
                i,
                None if self.stamp_ns is None else int(self.stamp_ns[i]),
                None if self.distance_m is None else float(self.distance_m[i]),
                None if self.winner_distance is None else float(self.winner_distance[i]),
                False if self.novel is None else bool(self.novel[i]),
                efficacy=None if self.efficacy is None else float(self.efficacy[i]),
                scan_novelty=_item(self.scan_novelty, i),
                place_novelty=_item(self.place_novelty, i),
            )


def _item(values: NDArray[np.float64] | None, i: int) -> float | None:
    """One result's value of an optional column."""
    return None if values is None else float(values[i])


class Sink(Protocol):
    """An output of a run: opened once, fed blocks, closed (or aborted) once."""

    def open(self, schema: Schema) -> None:
        """Prepare for results like ``schema`` (called before the first block)."""
        ...

    def observe(self, item: Any) -> None:
        """Look at an input before it is scored (a live scan or message); most ignore it."""
        ...

    def write(self, block: Block) -> None:
        """Take consecutive results."""
        ...

    def close(self, model: NoveltyModel | None = None) -> None:
        """Finish, with the model after the run (for what it shows); idempotent."""
        ...

    def abort(self) -> None:
        """Give up after a failed run (a file output leaves its target as it was)."""
        ...


class SinkBase:
    """Defaults for the optional parts of :class:`Sink`: nothing to open, observe or abort
    beyond closing."""

    def open(self, schema: Schema) -> None:
        """Keep ``schema`` as :attr:`schema`."""
        self.schema = schema

    def observe(self, item: Any) -> None:
        """Ignore inputs."""

    def write(self, block: Block) -> None:  # pragma: no cover - every sink has its own
        """Take consecutive results."""
        raise NotImplementedError

    def close(self, model: NoveltyModel | None = None) -> None:
        """Nothing to finish."""

    def abort(self) -> None:
        """Close."""
        self.close(None)
