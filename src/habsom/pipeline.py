"""The scoring pipeline: a log (or a stream of scans) in, novelty per presented scan out.

One line of data flow: a reader yields scans, :func:`~habsom.io.prepare.to_inputs` turns
ranges into the model's inputs, the presenter picks (and, by distance, averages) the scans
the model sees, the model returns novelty and the winner, and sinks write it.

:class:`ScoreConfig` holds every option of a run, one field per option, frozen and picklable
(so a run can be shipped to another process or machine unchanged). :func:`score_log` scores
a whole log; :func:`score_stream` (or a :class:`StreamScorer`) scores scans one by one as they
come (a live robot), with the same numbers; :func:`write_outputs` writes a result where the
configuration asks.

Examples
--------
>>> import numpy as np
>>> from habsom.io import ScanLog
>>> log = ScanLog(np.full((4, 16), 1.0), "ranges")
>>> result = score_log(log, ScoreConfig())
>>> result.novelty.round(3).tolist()
[1.0, 0.7, 0.494, 0.353]
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom import defaults
from habsom.core.protocol import NOVELTY_READOUTS, NoveltyModel, NoveltyReadout
from habsom.errors import InputError
from habsom.io.log import Kind, ScanLog
from habsom.timebase import TIME_BASES, TimeBase

if TYPE_CHECKING:
    from habsom.io.formats import ReadOptions
    from habsom.io.stream import Scan

__all__ = [
    "MAX_RING",
    "OUT_SUFFIXES",
    "ScoreConfig",
    "ScoreResult",
    "Scored",
    "StreamScorer",
    "apply_time_base",
    "build_model",
    "check_outputs",
    "measured_rate",
    "measured_spacing",
    "score_log",
    "score_stream",
    "stream_model",
    "write_outputs",
]

#: Output files ``score_log`` writes, by suffix.
OUT_SUFFIXES = (".csv", ".mcap")
#: Most sensors ``ring`` resamples onto (the model's input dimension).
MAX_RING = 4096
#: Scans scored per call of the model (a progress step).
CHUNK = 20_000

Report = Callable[[str], None]
Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class ScoreConfig:
    """Every option of a scoring run, one field each (the CLI's options map one to one).

    Attributes
    ----------
    fmt : str, default="auto"
        Input format (``"auto"`` sniffs; else a name from :data:`habsom.io.FORMATS`).
    topics : tuple of str
        Scan topic(s) of a bag; empty: every Range or LaserScan topic.
    odom_topic : str, optional
        ``nav_msgs/Odometry`` topic (default: the only one).
    sectors : int, default=16
        Sectors a LaserScan is reduced to.
    kind : {"ranges", "inputs"}, optional
        Force the meaning of the values (default: as the format says).
    time_column : str, optional
        The time column of a CSV, by name or position (default: ``time_s``, ``time``, ``t``).
    range_columns : tuple of str
        The scan columns of a CSV: names, globs or position ranges (``"1-16"``, from 0).
    max_range : float, default=4.0
        Threshold for ranges (m).
    ring : int, optional
        Resample a full sensor ring by angle onto this many sensors.
    every_m : float, optional
        Present one scan per this many metres of travel (needs odometry).
    every_k : int, default=1
        Else present every k-th scan.
    time_base : {"presentation", "second", "metre"}, default="presentation"
        Unit of the ``tau_*`` fields.
    rate : float, optional
        Presentations per second (default: measured from the presented scans' times).
    tau_winner, tau_neighbour, tau_recover : float, optional
        Time constants in ``time_base`` units (``None``: the model's own).
    model : str, default="som"
        Model of a fresh run, by registry name (ignored where ``state`` is given: the file
        names its model).
    novelty : {"efficacy", "mismatch", "combined"}, optional
        The model's readout (``None``: its own; a fresh model's: the efficacy).
    rows, cols : int, optional
        Map size of a fresh model (``None``: the model's default; a saved model keeps its own).
    filter_params : dict of str to float
        Other hyper-parameters of the model (``eta``, ``radius``, ``alpha``, ...), set on a
        fresh or a loaded model; those not given keep the model's values.
    state : path, optional
        Start from this saved model (else a fresh one).
    seed : int, default=0
        Seed of a fresh model's weights.
    learn : bool, default=True
        Learn while scoring.
    forget : bool, default=True
        Let unused units recover while learning.
    out : path, optional
        Where to write the result: ``.csv`` (a table) or ``.mcap``.
    threshold : float, default=0.5
        Novelty flagged novel from here up (an MCAP's ``/habsom/novel``).
    copy_topics : bool, default=False
        Copy the input's own messages (a bag's or an MCAP's) into an ``.mcap`` output.
    plot : path, optional
        Also draw novelty over distance, time or presentation (PNG).
    save : path, optional
        Save the model here afterwards.
    """

    # input
    fmt: str = "auto"
    topics: tuple[str, ...] = ()
    odom_topic: str | None = None
    sectors: int = defaults.SECTORS
    kind: Kind | None = None
    time_column: str | None = None
    range_columns: tuple[str, ...] = ()
    max_range: float = 4.0
    ring: int | None = None
    # presentation
    every_m: float | None = None
    every_k: int = 1
    # time base
    time_base: TimeBase = "presentation"
    rate: float | None = None
    tau_winner: float | None = None
    tau_neighbour: float | None = None
    tau_recover: float | None = None
    # model
    model: str = defaults.MODEL
    novelty: NoveltyReadout | None = None
    rows: int | None = None
    cols: int | None = None
    filter_params: dict[str, float] = field(default_factory=dict)
    state: Path | None = None
    seed: int = 0
    learn: bool = True
    forget: bool = True
    # outputs
    out: Path | None = None
    threshold: float = defaults.THRESHOLD
    copy_topics: bool = False
    plot: Path | None = None
    save: Path | None = None

    def __post_init__(self) -> None:
        if self.time_base not in TIME_BASES:
            raise ValueError(f"--time-base {self.time_base!r}: one of {', '.join(TIME_BASES)}")
        if self.novelty is not None and self.novelty not in NOVELTY_READOUTS:
            raise ValueError(f"--novelty {self.novelty!r}: one of {', '.join(NOVELTY_READOUTS)}")
        if self.out is not None and self.out.suffix.lower() not in OUT_SUFFIXES:
            raise ValueError(f"--out {self.out}: write a .csv or a .mcap file")
        if self.ring is not None and not 1 <= self.ring <= MAX_RING:
            raise ValueError(f"--ring {self.ring}: resample onto 1 to {MAX_RING} sensors")
        if self.plot is not None:  # the file really written: "e6" draws e6.png
            from habsom._atomic import figure_path

            object.__setattr__(self, "plot", figure_path(self.plot))

    def read_options(self) -> ReadOptions:
        """The reader's share of the options."""
        from habsom.io.formats import ReadOptions

        return ReadOptions(
            self.topics,
            self.odom_topic,
            self.sectors,
            self.kind,
            time_column=self.time_column,
            range_columns=self.range_columns,
        )

    def taus(self) -> dict[str, float | None]:
        """The time constants as given (``None``: not given), by parameter name."""
        return {
            "tau_winner": self.tau_winner,
            "tau_neighbour": self.tau_neighbour,
            "tau_recover": self.tau_recover,
        }


@dataclass
class ScoreResult:
    """Novelty of every presented scan of one log, with what a user needs beside it.

    Attributes
    ----------
    novelty : ndarray of float64, shape (n_presented,)
    winners : ndarray of int64, shape (n_presented,)
    inputs : ndarray of float64, shape (n_presented, dim)
        The presented inputs (as the model saw them).
    stamp_ns : ndarray of int64, optional
        Time of each presentation.
    distance_m : ndarray of float64, optional
        Path length at each presentation.
    n_scans : int
        Scans in the log (before presentation).
    winner_distance : ndarray of float64, shape (n_presented,), optional
        Distance ``|x - w_c|`` of each presented input to its winner, before the update.
    changes : dict of str to float
        The time constants set, converted to presentations.
    notes : list of str
        What the reader had to assume or repair.
    model : NoveltyModel
        The model after the run.
    """

    novelty: NDArray[np.float64]
    winners: NDArray[np.int64]
    inputs: NDArray[np.float64]
    stamp_ns: NDArray[np.int64] | None
    distance_m: NDArray[np.float64] | None
    n_scans: int
    model: NoveltyModel
    changes: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    winner_distance: NDArray[np.float64] | None = None


def apply_time_base(
    taus: dict[str, float | None],
    base: TimeBase,
    *,
    rate: float | None,
    spacing: float | None,
) -> dict[str, float]:
    """The time constants given (``None``: not given), converted to presentations."""
    from habsom.timebase import to_presentations

    return {
        k: to_presentations(v, base, rate=rate, spacing=spacing)
        for k, v in taus.items()
        if v is not None
    }


def measured_rate(stamp_ns: NDArray[np.int64] | None) -> float | None:
    """Presentations per second from their times (the median interval), if it can be told."""
    if stamp_ns is None or len(stamp_ns) < 2:
        return None
    dt = float(np.median(np.diff(stamp_ns))) / 1e9
    return 1.0 / dt if dt > 0 else None


def measured_spacing(dist: NDArray[np.float64] | None) -> float | None:
    """Metres per presentation from the path length, if it can be told."""
    if dist is None or len(dist) < 2 or dist[-1] <= dist[0]:
        return None
    return float(dist[-1] - dist[0]) / (len(dist) - 1)


def check_outputs(
    config: ScoreConfig, *, source: str | os.PathLike[str] | ScanLog | None = None
) -> None:
    """Check every output of ``config`` before any work, so that nothing is half done.

    No output may be the log ``source`` or another output; the table and the plot may not
    be the state file read either (saving the model back over it is allowed: it is
    written whole or not at all). See :mod:`habsom._atomic` for the rest of the policy.
    """
    from habsom._atomic import check_outputs as check

    log = None if isinstance(source, ScanLog) else source
    if config.copy_topics:
        from habsom.io.formats import detect_format

        if config.out is None or config.out.suffix.lower() != ".mcap":
            raise ValueError("--copy-topics copies the input's messages into an .mcap --out")
        fmt = config.fmt if config.fmt != "auto" or log is None else detect_format(log)
        if log is None or fmt != "ros":
            raise ValueError("--copy-topics: only a bag or an MCAP file has topics to copy")
    check([config.out, config.plot, config.save], inputs=[log])
    check([config.out, config.plot], inputs=[config.state])


def build_model(
    config: ScoreConfig, dim: int, changes: dict[str, float] | None = None
) -> NoveltyModel:
    """The model a run starts from: ``config.state`` loaded (any model), else a fresh
    ``config.model`` of ``dim`` inputs; then the hyper-parameters and readout asked for.

    Raises
    ------
    ValueError
        An unknown model, or a saved model that expects another number of inputs.
    """
    from habsom.models.registry import make_model
    from habsom.state import load_state

    size: dict[str, Any] = {
        k: v for k, v in (("rows", config.rows), ("cols", config.cols)) if v is not None
    }
    if config.state is not None and size:
        raise ValueError(
            f"--state {config.state}: a saved filter keeps its map size; drop --rows/--cols"
        )
    if size and config.state is None and config.model != "som":
        raise ValueError(f"--rows/--cols: the {config.model!r} model has no map size")
    filt = (
        load_state(config.state)
        if config.state
        else make_model(config.model, dim, seed=config.seed, **size)
    )
    params: dict[str, Any] = {**config.filter_params, **(changes or {})}
    if config.novelty is not None:
        params["novelty"] = config.novelty
    if params:
        filt = filt.with_params(**params)
    if filt.dim != dim:
        raise InputError(f"scans have {dim} values, the filter expects {filt.dim}")
    return filt


def score_log(
    source: str | os.PathLike[str] | ScanLog,
    config: ScoreConfig,
    *,
    report: Report | None = None,
    progress: Progress | None = None,
    read_progress: Progress | None = None,
) -> ScoreResult:
    """Score a whole log: read, prepare, present, and run the model over it in order.

    Parameters
    ----------
    source : path-like or ScanLog
        A log in any format :func:`habsom.io.read_log` reads, or one already read.
    config : ScoreConfig
    report : callable, optional
        Called with each line a user should see (reader notes, converted time constants).
    progress : callable, optional
        Called as ``progress(done, total)`` while scoring.
    read_progress : callable, optional
        Called as ``read_progress(done, total)`` while reading, by readers that know their
        size (the messages of a bag).

    Returns
    -------
    ScoreResult
        Nothing is written: see :func:`write_outputs`.

    Raises
    ------
    InputError
        A malformed log (refused whole, before the model changes) or one that does not fit
        the model; the file is named.
    """
    from habsom.io.prepare import to_inputs
    from habsom.io.present import present

    say = report or (lambda _line: None)
    if isinstance(source, ScanLog):
        log, name = source, None
    else:
        from habsom.io.formats import read_log

        options = replace(config.read_options(), progress=read_progress)
        log, name = read_log(source, config.fmt, options), Path(source)
    for note in log.notes:
        say(f"note: {note}")
    X = to_inputs(log, max_range=config.max_range, ring=config.ring)
    if config.ring is not None and log.angles is None and config.ring != log.values.shape[1]:
        k = log.values.shape[1]
        say(
            f"note: the log has no bearings: its {k} scan columns are taken as a full ring, "
            f"column 0 straight ahead, counter-clockwise, {360 / k:.4g} degrees apart"
        )
    shown = present(X, log, every_m=config.every_m, every_k=config.every_k)
    changes = apply_time_base(
        config.taus(),
        config.time_base,
        rate=config.rate if config.rate is not None else measured_rate(shown.stamp_ns),
        spacing=config.every_m
        if config.every_m is not None
        else measured_spacing(shown.distance_m),
    )
    if changes:
        say(
            "time constants in presentations: "
            + ", ".join(f"{k}={v:.4g}" for k, v in changes.items())
        )
    dim = shown.inputs.shape[1]
    try:
        model = build_model(config, dim, changes)
    except InputError as exc:
        raise InputError(f"{name}: {exc}" if name else str(exc)) from None
    Xp = model.check_batch(shown.inputs)  # refuses a bad log whole, before any update
    novelty = np.empty(len(Xp))
    winners = np.empty(len(Xp), dtype=np.int64)
    delta = np.empty(len(Xp))
    for lo in range(0, len(Xp), CHUNK):
        hi = min(lo + CHUNK, len(Xp))
        t = model.trace(Xp[lo:hi], learn=config.learn, forget=config.forget)
        novelty[lo:hi], winners[lo:hi], delta[lo:hi] = t.novelty, t.winners, t.distance
        if progress is not None:
            progress(hi, len(Xp))
    return ScoreResult(
        novelty,
        winners,
        Xp,
        shown.stamp_ns,
        shown.distance_m,
        len(X),
        model,
        changes,
        list(log.notes),
        delta,
    )


@dataclass(frozen=True)
class Scored:
    """The model's answer to one presentation of a stream.

    Attributes
    ----------
    novelty : float
    winner : int
        The best-matching unit.
    inputs : ndarray of float64, shape (dim,)
        What the model saw.
    index : int
        The scan the presentation was made at (counted from 0).
    stamp_ns : int, optional
    distance_m : float, optional
    """

    novelty: float
    winner: int
    inputs: NDArray[np.float64]
    index: int
    stamp_ns: int | None
    distance_m: float | None


class StreamScorer:
    """Score scans one at a time: inputs, presentation, one model step each.

    The incremental form of :func:`score_log`: fed the same scans, it gives the same
    novelty and winners, value for value (the model's ``step`` equals its ``process``).

    Parameters
    ----------
    model : NoveltyModel
        Scored (and, with ``config.learn``, trained) in place.
    config : ScoreConfig
        Its input, presentation and learning options apply; ``fmt``, topics and outputs
        do not.
    kind : {"ranges", "inputs"}, default="ranges"
        What the scans' values are (``config.kind`` overrides it).
    angles : ndarray, optional
        Bearings of the sensors, for ``config.ring`` (else an even ring is assumed).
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
        self.kind: Kind = config.kind or kind
        self.angles = angles
        self.presenter = Presenter(every_m=config.every_m, every_k=config.every_k)
        self._checked_ring = False

    def inputs(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """One scan's values as the model's inputs (normalised, resampled onto the ring)."""
        from habsom.io.prepare import check_full_ring
        from habsom.io.rings import resample_ring, ring_angles
        from habsom.preprocessing import ranges_to_inputs

        v = np.asarray(values, dtype=np.float64)
        x = (
            ranges_to_inputs(v, self.config.max_range, nan="no-echo")
            if self.kind == "ranges"
            else v
        )
        ring = self.config.ring
        if ring is None or ring == x.shape[-1]:
            return np.ascontiguousarray(x, dtype=np.float64)
        if ring < 1:
            raise InputError(f"--ring must be a positive number of sensors, got {ring}")
        angles = self.angles if self.angles is not None else ring_angles(x.shape[-1])
        if not self._checked_ring:
            check_full_ring(angles)
            self._checked_ring = True
        out: NDArray[np.float64] = resample_ring(x[None, :], angles, ring, start=float(angles[0]))[
            0
        ]
        return out

    def feed(self, scan: Scan) -> Scored | None:
        """Score one scan; ``None`` where the presenter holds it back.

        Raises
        ------
        InputError
            A scan that does not fit the model (its size) or holds bad values; the model is
            unchanged.
        """
        x = self.inputs(scan.values)
        if x.shape != (self.model.dim,):
            raise InputError(f"scans have {x.size} values, the filter expects {self.model.dim}")
        p = self.presenter.feed(x, stamp_ns=scan.stamp_ns, xy=scan.xy, distance_m=scan.distance_m)
        if p is None:
            return None
        c = self.config
        novelty = self.model.step(p.inputs, learn=c.learn, forget=c.forget)
        winner = self.model.last_winner
        assert winner is not None
        return Scored(novelty, winner, p.inputs, p.index, p.stamp_ns, p.distance_m)


def stream_model(config: ScoreConfig, dim: int) -> NoveltyModel:
    """The model of a stream: as :func:`build_model`, with the time constants converted by
    the configuration's own rate and spacing (a stream cannot measure them in advance)."""
    changes = apply_time_base(
        config.taus(), config.time_base, rate=config.rate, spacing=config.every_m
    )
    return build_model(config, dim, changes)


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
        Updated in place as the stream is read (see :func:`stream_model` to make one).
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
            scorer.angles = scans.angles  # a LaserScan's bearings come with its first scan
        got = scorer.feed(scan)
        if got is not None:
            yield got


def write_outputs(
    result: ScoreResult,
    config: ScoreConfig,
    *,
    title: str = "log",
    report: Report | None = None,
    source: str | os.PathLike[str] | None = None,
) -> None:
    """Write ``result`` where ``config`` asks: the table or MCAP, the plot, the model.

    Each file is written atomically; call :func:`check_outputs` before scoring so that a bad
    path fails before any work. ``source``: the log, for ``config.copy_topics``.
    """
    say = report or (lambda _line: None)
    if config.out is not None:
        copy = source if config.copy_topics else None
        _write(config.out, result, say, threshold=config.threshold, copy=copy)
    if config.plot is not None:
        _plot(config.plot, title, result.stamp_ns, result.distance_m, result.novelty)
    if config.save is not None:
        result.model.save(config.save)


def _write(
    out: Path,
    r: ScoreResult,
    say: Report,
    *,
    threshold: float = defaults.THRESHOLD,
    copy: str | os.PathLike[str] | None = None,
) -> None:
    from habsom.io import write_csv

    stamp = r.stamp_ns
    if out.suffix.lower() == ".mcap":
        from habsom.io.mcap_out import write_mcap

        if stamp is None:
            say("note: the input has no time; MCAP messages are 1 s apart from 0")
            stamp = np.arange(len(r.novelty), dtype=np.int64) * 10**9
        from habsom.io.bag_copy import bag_records

        write_mcap(
            out,
            stamp,
            r.novelty,
            r.inputs,
            winners=r.winners,
            winner_distance=r.winner_distance,
            threshold=threshold,
            efficacy=np.asarray(getattr(r.model, "efficacy", None), dtype=np.float64)
            if getattr(r.model, "efficacy", None) is not None
            else None,
            copy=bag_records(copy, say=say) if copy is not None else (),
        )
        return
    columns: dict[str, NDArray[Any]] = {}
    if stamp is not None:
        columns["time_s"] = stamp.astype(np.float64) / 1e9
    if r.distance_m is not None:
        columns["distance_m"] = r.distance_m
    columns["novelty"] = r.novelty
    columns["winner"] = r.winners
    if r.winner_distance is not None:
        columns["winner_distance"] = r.winner_distance
    write_csv(out, columns)


def _plot(
    path: Path,
    title: str,
    stamp: NDArray[np.int64] | None,
    dist: NDArray[np.float64] | None,
    novelty: NDArray[np.float64],
) -> None:
    """Novelty over distance, else time, else presentation; written atomically."""
    from habsom._atomic import atomic_path
    from habsom.viz.figures import plot_novelty

    if dist is not None:
        x, xlabel = dist, "distance travelled (m)"
    elif stamp is not None:
        x, xlabel = (stamp - stamp[0]).astype(np.float64) / 1e9, "time (s)"
    else:
        x, xlabel = np.arange(len(novelty), dtype=np.float64), "presentation"
    with atomic_path(path) as tmp:
        plot_novelty(tmp, [(f"novelty of {title}", novelty)], x=x, xlabel=xlabel)
