"""The place stage of a run: novelty at this place beside the scan's, from the odometry.

With ``place`` on, a :class:`~habsom.core.place.PlaceMemory` sits beside the run's model:
each presented scan's winner (the model's trace, read before the update) is read and learned
at the scan's place key, and the run's novelty becomes the combination
(:func:`~habsom.core.place_novelty.combine`, ``place_combine``) of the model's readout and
the novelty at this place. The keys come from the odometry the run already reads for
``every_m``:

``place="distance"``
    metres along the route: the path length the output's ``distance_m`` column shows (the
    log's own ``distance_m``, else summed from its ``x, y`` since its first scan), for
    repeated passes of a route, each log one pass;
``place="pose"``
    ``(x, y, heading)``: the odometry position and the direction of travel (the heading of
    the last step longer than :data:`MIN_STEP_M`; 0 before the first), for a robot that
    loops.

A log without the odometry a key needs is scored by the model's readout alone, and the run
says so (:data:`FALLBACK`); nothing fails. The output gains the columns ``scan_novelty`` (the
model's own readout) and ``place_novelty`` (the place readout the combination reads, the
memory's ``smoothed`` one; NaN where there is no key) only when ``place`` is on. A state file keeps the memory beside the model (its place section,
:func:`habsom.state.save_state`); ``state`` resumes it.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from habsom.errors import ParameterError

if TYPE_CHECKING:
    from pathlib import Path

    from habsom.core.place import PlaceMemory
    from habsom.core.protocol import NoveltyModel
    from habsom.io.log import ScanLog
    from habsom.pipeline.config import ScoreConfig
    from habsom.pipeline.record import Scored
    from habsom.sinks.base import Block, Schema

__all__ = [
    "FALLBACK",
    "IGNORED",
    "MIN_STEP_M",
    "OWN_PARAMS",
    "PLACE_CHOICES",
    "PLACE_COLUMNS",
    "PlaceOptions",
    "PlaceStage",
    "memory_of",
    "place_columns",
    "read_here",
    "save_model",
]

PlaceChoice = Literal["off", "distance", "pose"]
#: ``place``'s values: off, or the kind of place key.
PLACE_CHOICES: tuple[PlaceChoice, ...] = ("off", "distance", "pose")
#: The output columns a place-aware run adds (declared in :data:`habsom.sinks.base.COLUMNS`).
PLACE_COLUMNS = ("scan_novelty", "place_novelty")
#: A step of the odometry shorter than this (m) leaves the direction of travel as it was.
MIN_STEP_M = 1e-3
#: What a run says when its scans have no place key (the scan readout is used instead).
FALLBACK = (
    "warning: place={kind}: {why}; the novelty is the scan readout alone (place_novelty: nan)"
)
#: What a run without ``place`` says of a state file that holds a place memory.
IGNORED = (
    "note: {state} holds a place memory; without place it is not read, and a state saved "
    "by this run holds the model alone"
)
#: The place memory's parameters with options of their own (``place``, ``place_tolerance``):
#: ``place_params`` may set every other one.
OWN_PARAMS = ("kind", "tolerance")


@dataclass(frozen=True)
class PlaceOptions:
    """Whether and how a run reads novelty at this place.

    Attributes
    ----------
    place : {"off", "distance", "pose"}, default="off"
        The place key (module docstring), or off: the run as without a place memory.
    place_tolerance : float or "auto", default="auto"
        Size of a place (m): :data:`habsom.core.place.PLACE_PARAMS`' ``tolerance``.
    place_combine : {"noisy-or", "max", "missing", "place"}, default="noisy-or"
        How the scan and place readouts combine
        (:data:`habsom.core.place_novelty.COMBINATIONS`).
    place_params : dict of str to float
        Other parameters of a fresh place memory (``heading_tolerance``, ``calibration``,
        ``budget``, ``alpha``, ``y0``, ``tau_winner``, ``tau_recover``; in presentations).
    """

    place: PlaceChoice = "off"
    place_tolerance: float | Literal["auto"] = "auto"
    place_combine: str = "noisy-or"
    place_params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.place not in PLACE_CHOICES:
            raise ParameterError(f"place={self.place!r}: one of {', '.join(PLACE_CHOICES)}")
        if self.place == "off":
            return
        from habsom.core.place_novelty import COMBINATIONS

        if self.place_combine not in COMBINATIONS:
            raise ParameterError(
                f"place_combine={self.place_combine!r}: one of {', '.join(COMBINATIONS)}"
            )
        own = [k for k in self.place_params if k in OWN_PARAMS]
        if own:
            raise ParameterError(f"place_params: {own[0]} has an option of its own")
        self.memory_params()  # checked against the place memory's table

    def memory_params(self) -> dict[str, Any]:
        """The parameters of a fresh place memory (checked: :class:`PlaceParams`)."""
        from habsom.core.place import PlaceParams

        kw = {"kind": self.place, "tolerance": self.place_tolerance, **self.place_params}
        try:
            PlaceParams(**kw)
        except TypeError as exc:  # a name the memory has not
            raise ParameterError(f"place_params: {exc}") from None
        return kw


def save_model(
    path: str | os.PathLike[str], model: NoveltyModel, memory: PlaceMemory | None
) -> None:
    """Save ``model`` (and, where a run has one, its place memory in the same file)."""
    if memory is None:
        model.save(path)
        return
    from habsom.state import save_state

    save_state(path, model, place=memory)


def place_columns(blocks: Sequence[Block]) -> dict[str, Any]:
    """The place columns of consecutive blocks, as one (``None`` where they have none), by
    name: keywords of :class:`~habsom.sinks.base.Block`."""
    out: dict[str, Any] = {}
    for name in PLACE_COLUMNS:
        parts = [getattr(b, name) for b in blocks if getattr(b, name) is not None]
        out[name] = np.concatenate(parts) if parts else None
    return out


def read_here(
    stage: PlaceStage | None,
    block: Block,
    log: ScanLog,
    idx: NDArray[np.int64],
    s: NDArray[np.float64] | None,
    threshold: float,
) -> None:
    """A block of a log's results read at this place by ``stage`` (none: left as it is;
    see :meth:`PlaceStage.apply`)."""
    if stage is not None:
        stage.apply(block, stage.block_keys(log, idx, s), threshold)


def memory_of(stage: PlaceStage | None) -> PlaceMemory | None:
    """The place memory of a run's stage (``None``: place off)."""
    return None if stage is None else stage.memory


def _load(state: Path | None) -> PlaceMemory | None:
    """The place memory of a state file (``None``: no file, or none in it)."""
    from habsom.state import load_place

    return None if state is None else load_place(state)


class _Pose:
    """The direction of travel at each scan, carried from block to block."""

    def __init__(self) -> None:
        self.xy: tuple[float, float] | None = None
        self.heading = 0.0

    def of(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(x, y, heading)`` of each scan of the next positions ``xy`` (shape (n, 2))."""
        out = np.empty((len(xy), 3))
        for i, (x, y) in enumerate(xy.tolist()):
            if self.xy is not None:
                dx, dy = x - self.xy[0], y - self.xy[1]
                if math.hypot(dx, dy) >= MIN_STEP_M:
                    self.heading = math.atan2(dy, dx)
                    self.xy = (x, y)
            else:
                self.xy = (x, y)
            out[i] = (x, y, self.heading)
        return out


class PlaceStage:
    """A run's place memory and how it reads each presentation (module docstring).

    Parameters
    ----------
    options : PlaceOptions
        ``place`` not ``"off"``.
    memory : PlaceMemory
        The memory (fresh, or resumed from a state file).
    learn, forget : bool
        As the run's model.
    say : callable, optional
        Called with the fallback's line, once.
    """

    def __init__(
        self,
        options: PlaceOptions,
        memory: PlaceMemory,
        *,
        learn: bool = True,
        forget: bool = True,
        say: Callable[[str], None] | None = None,
    ) -> None:
        self.options, self.memory = options, memory
        self.learn, self.forget = learn, forget
        self._say = say or (lambda _line: None)
        self._warned = False
        self._pose = _Pose()
        self._here: NDArray[np.float64] | None = None

    @classmethod
    def start(
        cls, config: ScoreConfig, model: NoveltyModel, say: Callable[[str], None] | None = None
    ) -> PlaceStage | None:
        """The stage of a run (``None`` where ``place`` is off): the memory saved in
        ``config.state`` where the file has one, else a fresh one for ``model``'s units."""
        from habsom.core.place import PlaceMemory, PlaceStateError, unit_count
        from habsom.state import read_place

        o: PlaceOptions = config.places
        state = config.scoring.state
        if o.place == "off":
            if state is not None and say is not None and read_place(state) is not None:
                say(IGNORED.format(state=state))
            return None
        memory = _load(state)
        if memory is not None:
            if memory.n_units != unit_count(model):
                raise PlaceStateError(
                    f"{state}: the place memory has {memory.n_units} units, the model "
                    f"{unit_count(model)}"
                )
            if memory.params.kind != o.place:
                raise ParameterError(
                    f"place={o.place}: {state} holds a place memory of {memory.params.kind} keys"
                )
        else:
            memory = PlaceMemory.for_model(model, **o.memory_params())
        m = config.scoring
        return cls(o, memory, learn=m.learn, forget=m.forget, say=say)

    @classmethod
    def begin(
        cls,
        config: ScoreConfig,
        model: NoveltyModel,
        schema: Schema,
        say: Callable[[str], None] | None = None,
    ) -> tuple[PlaceStage | None, Schema]:
        """The stage of a run (:meth:`start`) and the ``schema`` of its results, with the
        place columns where the stage reads them."""
        stage = cls.start(config, model, say)
        return stage, replace(schema, has_place=stage is not None)

    # ------------------------------------------------------------------ keys
    def block_keys(
        self, log: ScanLog, idx: NDArray[np.int64], s: NDArray[np.float64] | None
    ) -> NDArray[np.float64] | None:
        """The keys of a block's presented rows ``idx`` (``s``: the block's path length),
        ``None`` (said once) where the log has no odometry for them."""
        if self.options.place == "distance":
            if s is None:
                return self._fallback("the log has no odometry (x, y or distance_m)")
            out: NDArray[np.float64] = s[idx]
            return out
        if log.xy is None:
            return self._fallback("the log has no odometry positions (x, y)")
        return self._pose.of(log.xy)[idx]

    def see(self, scan: Any) -> None:
        """Follow one streamed scan's odometry (every scan, presented or not, so that the
        direction of travel follows the robot)."""
        if self.options.place == "pose":
            xy = scan.xy
            self._here = None if xy is None else self._pose.of(np.array([xy], dtype=float))[0]

    def presented_key(self, distance_m: float | None) -> NDArray[np.float64] | None:
        """The key of the streamed scan just presented (``distance_m``: its path length;
        the pose: the last scan :meth:`see` saw), ``None`` (said once) without odometry."""
        if self.options.place == "pose":
            if self._here is None:
                return self._fallback("the scans carry no odometry positions (x, y)")
            return self._here
        if distance_m is None:
            return self._fallback("the scans carry no odometry (x, y or distance_m)")
        return np.array([float(distance_m)])

    def _fallback(self, why: str) -> NDArray[np.float64] | None:
        """No key: said once; ``None``."""
        if not self._warned:
            self._say(FALLBACK.format(kind=self.options.place, why=why))
            self._warned = True
        return None

    # ------------------------------------------------------------------ readout
    def apply(self, block: Block, keys: NDArray[np.float64] | None, threshold: float) -> None:
        """``block`` (a batch of the model's results) read at this place, in place: its
        novelty the combination, its ``novel`` flags again, the place columns set."""
        from habsom.core.place_novelty import combine

        scan = block.novelty
        block.scan_novelty = scan
        if keys is None or not len(block):
            block.place_novelty = np.full(len(block), np.nan)
            return
        here = self.memory.process(block.winners, keys, learn=self.learn, forget=self.forget)
        block.place_novelty = here.smoothed  # the place readout the combination reads
        block.novelty = combine(self.options.place_combine, scan, here)
        block.novel = block.novelty >= threshold

    def record(self, scored: Scored, key: NDArray[np.float64] | None, threshold: float) -> Scored:
        """One streamed result read at this place (as :meth:`apply`, a block of one)."""
        from habsom.sinks.base import Block

        b = Block.of(scored)
        self.apply(b, None if key is None else key[None], threshold)
        assert b.place_novelty is not None
        novelty = float(b.novelty[0])
        return replace(
            scored,
            novelty=novelty,
            novel=novelty >= threshold,
            scan_novelty=scored.novelty,
            place_novelty=float(b.place_novelty[0]),
        )
