"""A scoring run's options, in four parts: what reads, what presents, what scores, what writes.

:class:`ScoreConfig` is frozen and picklable (a run can be shipped to another process or
machine unchanged). It is made of

- :class:`~habsom.io.formats.ReadOptions` (``read``): what the reader takes, beside ``fmt``;
- :class:`PresentOptions` (``present``): how scans become inputs and which are presented
  (every k-th, every m metres), and the time base of the time constants;
- :class:`ModelOptions` (``scoring``): which model, from which state, with which
  hyper-parameters, learning or not;
- :class:`WriteOptions` (``output``): where the result goes.

Every option is also a keyword of :class:`ScoreConfig` itself and readable as its attribute
(``ScoreConfig(every_m=0.1).every_m``), so a caller never needs to know which part holds it.

Examples
--------
>>> c = ScoreConfig(every_k=2, learn=False)
>>> c.present.every_k, c.scoring.learn, c.every_k
(2, False, 2)
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from habsom import defaults
from habsom.core.params import Interval, Param, Table, check
from habsom.core.protocol import NOVELTY_READOUTS, NoveltyReadout
from habsom.errors import ParameterError
from habsom.io.formats import ReadOptions
from habsom.pipeline.place import PlaceOptions
from habsom.timebase import TIME_BASES, TimeBase

__all__ = [
    "MAX_RING",
    "MODEL_OPTION_PARAMS",
    "PRESENT_PARAMS",
    "WRITE_PARAMS",
    "ModelOptions",
    "PresentOptions",
    "ScoreConfig",
    "WriteOptions",
]

#: Most sensors ``ring`` resamples onto (the model's input dimension).
MAX_RING = 4096

_POSITIVE = (Interval(float, 0, None, "neither"),)
#: The numbers of :class:`PresentOptions` and the values each accepts (finite, in range);
#: those of :data:`_OPTIONAL` may also be ``None`` (not given).
PRESENT_PARAMS: Table = (
    Param("max_range", "threshold for ranges (m)", _POSITIVE),
    Param("every_m", "present one scan per this many metres", _POSITIVE),
    Param("every_k", "else present every k-th scan", (Interval(int, 1),)),
    Param("rate", "presentations per second", _POSITIVE),
    Param("tau_winner", "time constant of the winner, in time_base units", _POSITIVE),
    Param("tau_neighbour", "time constant of the neighbours, in time_base units", _POSITIVE),
    Param("tau_recover", "time constant of recovery, in time_base units", _POSITIVE),
)
#: The numbers of :class:`ModelOptions` and the values each accepts (numpy seeds a generator
#: with a non-negative integer only).
MODEL_OPTION_PARAMS: Table = (
    Param("seed", "seed of a fresh model's weights", (Interval(int, 0, None),)),
    Param("delay", "most presentations a scan waits to be learned", (Interval(int, 0, None),)),
)
#: The numbers of :class:`WriteOptions` and the values each accepts.
WRITE_PARAMS: Table = (
    Param("threshold", "novelty flagged novel from here up", (Interval(float, 0, None),)),
)
_OPTIONAL = {"every_m", "rate", "tau_winner", "tau_neighbour", "tau_recover", "delay"}


@dataclass(frozen=True)
class PresentOptions:
    """How scans become the model's inputs, which are presented, and in which time base.

    Attributes
    ----------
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

    Every number must be finite and positive (:data:`PRESENT_PARAMS`).
    """

    max_range: float = defaults.MAX_RANGE
    ring: int | None = None
    every_m: float | None = None
    every_k: int = 1
    time_base: TimeBase = "presentation"
    rate: float | None = None
    tau_winner: float | None = None
    tau_neighbour: float | None = None
    tau_recover: float | None = None

    def __post_init__(self) -> None:
        if self.time_base not in TIME_BASES:
            raise ParameterError(f"time_base={self.time_base!r}: one of {', '.join(TIME_BASES)}")
        check(self, PRESENT_PARAMS, optional=_OPTIONAL)
        if self.ring is not None and not 1 <= self.ring <= MAX_RING:
            raise ParameterError(f"ring={self.ring}: resample onto 1 to {MAX_RING} sensors")

    def taus(self) -> dict[str, float | None]:
        """The time constants as given (``None``: not given), by parameter name."""
        return {
            "tau_winner": self.tau_winner,
            "tau_neighbour": self.tau_neighbour,
            "tau_recover": self.tau_recover,
        }


@dataclass(frozen=True)
class ModelOptions:
    """The model a run scores with, and how it runs.

    Attributes
    ----------
    model : str, default="som"
        Model of a fresh run, by registry name (ignored where ``state`` is given: the file
        names its model).
    novelty : {"efficacy", "mismatch", "combined"}, optional
        The model's readout (``None``: its own; a fresh model's: the efficacy).
    rows, cols : int, optional
        Map size of a fresh model (``None``: the model's default; a saved model keeps its own).
    model_params : dict of str to float
        Other hyper-parameters of the model (``eta``, ``radius``, ``alpha``, ...), set on a
        fresh or a loaded model; those not given keep the model's values.
    state : path, optional
        Start from this saved model (else a fresh one).
    seed : int, default=0
        Seed of a fresh model's weights, at least 0.
    learn : bool, default=True
        Learn while scoring.
    forget : bool, default=True
        Let unused units recover while learning.
    delay : int, optional
        Learn each scan up to this many presentations after scoring it
        (:class:`~habsom.pipeline.delayed.DelayedLearning`, docs/streaming.md); ``None``:
        not given (a fresh model: none; a saved one keeps its own), ``0``: none.
    delay_form : {"rolling", "block", "hold", "defer"}, optional
        How the scans wait (``None``: the saved model's, else
        :data:`~habsom.pipeline.delayed.DEFAULT_FORM`); only with a delay.
    """

    model: str = defaults.MODEL
    novelty: NoveltyReadout | None = None
    rows: int | None = None
    cols: int | None = None
    model_params: dict[str, float] = field(default_factory=dict)
    state: Path | None = None
    seed: int = 0
    learn: bool = True
    forget: bool = True
    delay: int | None = None
    delay_form: str | None = None

    def __post_init__(self) -> None:
        from habsom.pipeline.delayed import FORMS

        check(self, MODEL_OPTION_PARAMS, optional=_OPTIONAL)
        if self.delay_form is not None and self.delay_form not in FORMS:
            raise ParameterError(f"delay_form={self.delay_form!r}: one of {', '.join(FORMS)}")
        if self.delay_form is not None and not self.delay and (self.delay == 0 or not self.state):
            raise ParameterError(
                f"delay_form={self.delay_form}: a form of delay; give a delay above 0 too"
            )
        if self.novelty is not None and self.novelty not in NOVELTY_READOUTS:
            raise ParameterError(f"novelty={self.novelty!r}: one of {', '.join(NOVELTY_READOUTS)}")


@dataclass(frozen=True)
class WriteOptions:
    """Where a run's result goes.

    Attributes
    ----------
    out : path, optional
        The result: its suffix chooses the sink (``.csv`` a table, ``.mcap`` messages; see
        :data:`habsom.sinks.SINKS`).
    threshold : float, default=0.5
        Novelty flagged novel from here up (an MCAP's ``/habsom/novel``): a finite number,
        at least 0.
    copy_topics : bool, default=False
        Copy the input's own messages (a bag's or an MCAP's) into an ``.mcap`` output.
    plot : path, optional
        Also draw novelty over distance, time or presentation (PNG).
    save : path, optional
        Save the model here afterwards.
    """

    out: Path | None = None
    threshold: float = defaults.THRESHOLD
    copy_topics: bool = False
    plot: Path | None = None
    save: Path | None = None

    def __post_init__(self) -> None:
        check(self, WRITE_PARAMS)
        if self.out is not None:
            from habsom.sinks import out_suffixes

            if self.out.suffix.lower() not in out_suffixes():
                known = " or a ".join(out_suffixes())
                raise ParameterError(f"out={self.out}: write a {known} file")
        if self.plot is not None:  # the file really written: "e6" draws e6.png
            from habsom._atomic import figure_path

            object.__setattr__(self, "plot", figure_path(self.plot))


_PARTS: dict[str, type[Any]] = {
    "read": ReadOptions,
    "present": PresentOptions,
    "scoring": ModelOptions,
    "output": WriteOptions,
    "places": PlaceOptions,
}
#: Option name -> the part that holds it.
_OWNER: dict[str, str] = {
    f.name: part
    for part, cls in _PARTS.items()
    for f in fields(cls)
    if f.name != "progress"  # a reader's callback, not an option of the run
}
#: Older names of options.
_ALIASES = {"filter_params": "model_params"}


@dataclass(frozen=True, init=False)
class ScoreConfig:
    """Every option of a scoring run, in four parts (see the module docstring).

    Parameters
    ----------
    read, present, scoring, output : the parts, optional
        Default: each part's defaults.
    places : PlaceOptions, optional
        Whether and how novelty is read at this place too (:mod:`habsom.pipeline.place`;
        default: not).
    fmt : str, default="auto"
        Input format (``"auto"`` sniffs; else a name from :data:`habsom.io.FORMATS`).
    **options
        Any option of a part by its name (``every_m=0.1``, ``out=Path("n.csv")``), set on
        top of the parts given.

    Raises
    ------
    TypeError
        An option no part has.
    ParameterError
        An option out of its range (named by its parameter name).
    """

    fmt: str
    read: ReadOptions
    present: PresentOptions
    scoring: ModelOptions
    output: WriteOptions
    places: PlaceOptions

    def __init__(
        self,
        read: ReadOptions | None = None,
        present: PresentOptions | None = None,
        scoring: ModelOptions | None = None,
        output: WriteOptions | None = None,
        *,
        fmt: str = "auto",
        places: PlaceOptions | None = None,
        **options: Any,
    ) -> None:
        given: dict[str, Any] = {"read": read, "present": present, "scoring": scoring}
        given |= {"output": output, "places": places}
        by_part: dict[str, dict[str, Any]] = {part: {} for part in _PARTS}
        for name, value in options.items():
            name = _ALIASES.get(name, name)
            if name not in _OWNER:
                raise TypeError(f"ScoreConfig has no option {name!r}")
            by_part[_OWNER[name]][name] = value
        for part, cls in _PARTS.items():
            base = given[part]
            kw = by_part[part]
            value = (cls(**kw) if kw else cls()) if base is None else replace(base, **kw)
            object.__setattr__(self, part, value)
        object.__setattr__(self, "fmt", fmt)

    def __getattr__(self, name: str) -> Any:
        """An option by its name, from the part that holds it."""
        part = _OWNER.get(_ALIASES.get(name, name))
        if part is None or part not in self.__dict__:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return getattr(self.__dict__[part], _ALIASES.get(name, name))

    def with_options(self, **options: Any) -> ScoreConfig:
        """A copy with ``options`` (any option by its name) changed."""
        return ScoreConfig(
            self.read,
            self.present,
            self.scoring,
            self.output,
            fmt=self.fmt,
            places=self.places,
            **options,
        )

    def options(self) -> dict[str, Any]:
        """Every option by its name (``fmt`` and those of the parts), flat."""
        out: dict[str, Any] = {"fmt": self.fmt}
        for name, part in _OWNER.items():
            out[name] = getattr(self.__dict__[part], name)
        return out

    def read_options(self) -> ReadOptions:
        """The reader's share of the options."""
        return self.read

    def taus(self) -> dict[str, float | None]:
        """The time constants as given (``None``: not given), by parameter name."""
        return self.present.taus()
