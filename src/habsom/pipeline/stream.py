"""Score scans one at a time: the incremental form of the run, for streams and live use."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NoveltyModel
from habsom.errors import InputError
from habsom.io.log import Kind
from habsom.pipeline.config import ScoreConfig
from habsom.pipeline.place import PlaceStage
from habsom.pipeline.record import Scored

if TYPE_CHECKING:
    from habsom.io.stream import Scan

__all__ = ["StreamScorer", "score_stream"]


def _warn(line: str) -> None:
    """What a stream's place stage says, as a warning (its fallback: the library's)."""
    import warnings

    from habsom.core.place_novelty import PlaceFallbackWarning

    fallback = line.startswith("warning: ")
    kind = PlaceFallbackWarning if fallback else UserWarning
    warnings.warn(line.removeprefix("warning: ").removeprefix("note: "), kind, stacklevel=4)


class StreamScorer:
    """Score scans one at a time: inputs, presentation, one model step each.

    The incremental form of :func:`~habsom.pipeline.score_log`: fed the same scans, it gives
    the same novelty and winners, value for value (the model's ``step`` equals its
    ``process``).

    Parameters
    ----------
    model : NoveltyModel
        Scored (and, with ``config.learn``) trained in place.
    config : ScoreConfig
        Its input, presentation, learning and place options apply (:attr:`place`: the
        place stage, ``None`` where ``place`` is off), and its ``threshold`` (a result's
        ``novel``); ``fmt``, topics and outputs do not.
    kind : {"ranges", "inputs"}, default="ranges"
        What the scans' values are (``config.kind`` overrides it).
    angles : ndarray, optional
        Bearings of the sensors, for ``config.ring``; else those the first scan carries
        (:attr:`~habsom.io.stream.Scan.angles`), else an even ring is assumed.
    """

    def __init__(
        self,
        model: NoveltyModel,
        config: ScoreConfig,
        *,
        kind: Kind = "ranges",
        angles: NDArray[np.float64] | None = None,
    ) -> None:
        from habsom.io.present import Presenter

        self.model = model
        self.config = config
        self.kind: Kind = config.read.kind or kind
        self.angles = angles
        p = config.present
        self.presenter = Presenter(every_m=p.every_m, every_k=p.every_k)
        self._learn, self._forget = config.scoring.learn, config.scoring.forget
        self._threshold = config.output.threshold
        self._checked_ring = False
        self.place = PlaceStage.start(config, model, _warn)

    def inputs(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """One scan's values as the model's inputs (normalised, resampled onto the ring)."""
        from habsom.io.prepare import check_full_ring
        from habsom.io.rings import resample_ring, ring_angles
        from habsom.preprocessing import ranges_to_inputs

        v = np.asarray(values, dtype=np.float64)
        p = self.config.present
        x = ranges_to_inputs(v, p.max_range, nan="no-echo") if self.kind == "ranges" else v
        ring = p.ring
        if ring is None or ring == x.shape[-1]:
            return np.ascontiguousarray(x, dtype=np.float64)
        if ring < 1:
            raise InputError(f"ring={ring}: a positive number of sensors")
        angles = self.angles if self.angles is not None else ring_angles(x.shape[-1])
        if not self._checked_ring:
            check_full_ring(angles)
            self._checked_ring = True
        out: NDArray[np.float64] = resample_ring(x[None, :], angles, ring, start=float(angles[0]))[
            0
        ]
        return out

    def feed(self, scan: Scan, *, recv_ns: int | None = None) -> Scored | None:
        """Score one scan; ``None`` where the presenter holds it back.

        Raises
        ------
        InputError
            A scan that does not fit the model (its size) or holds bad values; the model is
            unchanged.
        """
        if self.angles is None and scan.angles is not None:
            self.angles = scan.angles  # a LaserScan's bearings come with its first scan
        x = self.inputs(scan.values)
        if x.shape != (self.model.dim,):
            raise InputError(f"scans have {x.size} values, the filter expects {self.model.dim}")
        if self.place is not None:
            self.place.see(scan)
        p = self.presenter.feed(x, stamp_ns=scan.stamp_ns, xy=scan.xy, distance_m=scan.distance_m)
        if p is None:
            return None
        novelty = self.model.step(p.inputs, learn=self._learn, forget=self._forget)
        winner = self.model.last_winner
        assert winner is not None
        distance = getattr(self.model, "last_distance", None)
        efficacy = getattr(self.model, "last_efficacy", None)
        got = Scored(
            novelty,
            winner,
            p.inputs,
            p.index,
            p.stamp_ns,
            p.distance_m,
            None if distance is None else float(distance),
            novelty >= self._threshold,
            recv_ns,
            None if efficacy is None else float(efficacy),
        )
        if self.place is None:
            return got
        return self.place.record(got, self.place.presented_key(p.distance_m), self._threshold)


def score_stream(
    scans: Iterable[Scan],
    model: NoveltyModel,
    config: ScoreConfig,
    *,
    kind: Kind | None = None,
    angles: NDArray[np.float64] | None = None,
) -> Iterator[Scored]:
    """Score a stream of scans as they come; one :class:`Scored` per presentation.

    Parameters
    ----------
    scans : iterable of Scan
        A :class:`~habsom.io.stream.ScanStream` (its ``kind`` and ``angles`` are used) or
        any iterable of scans.
    model : NoveltyModel
        Updated in place as the stream is read (see
        :func:`~habsom.pipeline.stream_model` to make one).
    config : ScoreConfig
    kind, angles
        For a plain iterable: what the values are (default ``"ranges"``) and the sensors'
        bearings.

    Examples
    --------
    >>> from habsom import NoveltyFilter
    >>> from habsom.io.stream import Scan
    >>> scans = [Scan(np.full(16, 1.0)) for _ in range(3)]
    >>> [round(s.novelty, 3) for s in score_stream(scans, NoveltyFilter(16), ScoreConfig())]
    [1.0, 0.7, 0.494]
    """
    from habsom.io.stream import ScanStream

    k: Kind = kind or "ranges"
    if isinstance(scans, ScanStream):
        k = kind or scans.kind
    scorer = StreamScorer(model, config, kind=k, angles=angles)
    for scan in scans:
        if scorer.angles is None and isinstance(scans, ScanStream):
            scorer.angles = scans.angles  # a reader may learn them from its first scan
        got = scorer.feed(scan)
        if got is not None:
            yield got
