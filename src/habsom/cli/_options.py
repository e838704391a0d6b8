"""Options shared by the commands, with one naming scheme and defaults read from the library.

The scheme: an option for a physical quantity ends in its unit (``--max-range-m``,
``--every-m``, ``--rate-hz``, ``--length-m``); the time constants ``--tau-*`` take the unit
that ``--time-base`` names (presentation, second or metre). Older names stay as hidden
aliases. Defaults are never copied here: they come from :class:`habsom.FilterParams` and the
signature of :class:`habsom.NoveltyFilter`, so the help cannot drift from the library.
"""

from __future__ import annotations

import inspect
from enum import Enum
from typing import Annotated, Any

import typer

from habsom.models.registry import MODELS
from habsom.models.som import FilterParams, NoveltyFilter

__all__ = [
    "DEFAULTS",
    "MAP_PANEL",
    "ModelChoice",
    "ModelParams",
    "filter_params",
    "model_params",
    "pick",
]

#: ``--model``'s choices: the registry's names.
ModelChoice = Enum("ModelChoice", {k: k for k in MODELS}, type=str)  # type: ignore[misc]

MAP_PANEL = "Map and filter"
_SIGNATURE = inspect.signature(NoveltyFilter.__init__).parameters
_PARAMS = FilterParams()
#: The library's defaults of the map and filter options, by parameter name.
DEFAULTS: dict[str, Any] = {
    "rows": _SIGNATURE["rows"].default,
    "cols": _SIGNATURE["cols"].default,
    **{k: getattr(_PARAMS, k) for k in FilterParams.__dataclass_fields__},
}


def _default(name: str) -> str:
    v = DEFAULTS[name]
    return "eta" if v is None else f"{v:g}" if isinstance(v, float) else str(v)


def _opt(name: str, help_: str, **kw: Any) -> Any:
    return typer.Option(
        f"--{name.replace('_', '-')}",
        help=f"{help_} [default: {_default(name)}]",
        show_default=False,
        rich_help_panel=MAP_PANEL,
        **kw,
    )


Rows = Annotated[int | None, _opt("rows", "Map rows of a fresh filter.", min=1, metavar="N")]
Cols = Annotated[int | None, _opt("cols", "Map columns of a fresh filter.", min=1, metavar="N")]
Eta = Annotated[
    float | None,
    _opt("eta", "Winner's learning rate, in [0, 1].", min=0, max=1, metavar="ETA"),
]
EtaNeighbour = Annotated[
    float | None,
    _opt("eta_neighbour", "Neighbours' learning rate, in [0, 1].", min=0, max=1, metavar="ETA"),
]
Radius = Annotated[
    int | None,
    _opt("radius", "Neighbourhood radius (grid units, square).", min=0, metavar="N"),
]
Alpha = Annotated[float | None, _opt("alpha", "Habituation recovery constant α.", metavar="A")]
Y0 = Annotated[float | None, _opt("y0", "Resting synaptic efficacy y₀.", metavar="Y0")]


def tau_option(name: str, what: str) -> Any:
    """A ``--tau-*`` option: its meaning and the library's default in presentations."""
    return typer.Option(
        metavar="TAU",
        help=f"{what}, in --time-base units. [default: the model's own; fresh: "
        f"{_default(name)} presentations]",
        show_default=False,
    )


def filter_params(**given: float | None) -> dict[str, float]:
    """The hyper-parameters given on the command line (``None``: not given)."""
    return {k: v for k, v in given.items() if v is not None}


def pick(new: Any, old: Any, new_name: str, old_name: str) -> Any:
    """The value of an option given by its name or by its older, hidden alias."""
    if new is not None and old is not None:
        raise typer.BadParameter(f"give {new_name} or {old_name}, not both")
    return new if new is not None else old


# ---------------------------------------------------------------------------------------
# Run options shared by score, live and view: declared once, each an Annotated alias.
# ---------------------------------------------------------------------------------------

from pathlib import Path  # noqa: E402

from habsom import defaults  # noqa: E402
from habsom.core.protocol import NOVELTY_READOUTS  # noqa: E402
from habsom.pipeline.delayed import DEFAULT_FORM, FORMS  # noqa: E402
from habsom.timebase import TimeBase  # noqa: E402

NoveltyChoice = Enum("NoveltyChoice", {k: k for k in NOVELTY_READOUTS}, type=str)  # type: ignore[misc]
SOM = ModelChoice(defaults.MODEL)
PresetChoice = Enum("PresetChoice", {k: k for k in defaults.PRESETS}, type=str)  # type: ignore[misc]

Threshold = Annotated[
    float | None,
    typer.Option(
        metavar="T",
        help="A scan is novel where its novelty is at or above T (the CSV's novel column, "
        "/habsom/novel, the plot's line). Every readout is high when novel: efficacy (the "
        "paper's) while the winner is not yet habituated, mismatch when the scan is matched "
        "badly, combined when either. [default: the --preset's: "
        + ", ".join(f"{k} {v['threshold']:g}" for k, v in defaults.PRESETS.items())
        + "]",
        show_default=False,
    ),
]
Sectors = Annotated[
    int, typer.Option(min=1, metavar="N", help="Sectors a LaserScan is reduced to.")
]
OdomTopic = Annotated[
    str | None,
    typer.Option(metavar="TOPIC", help="nav_msgs/Odometry topic (default: the only one)."),
]
Ring = Annotated[
    int | None,
    typer.Option(min=1, metavar="N", help="Resample a full sensor ring by angle onto this many."),
]
EveryM = Annotated[
    float | None,
    typer.Option(
        "--every-m",
        metavar="M",
        help="Present one scan per this many metres of travel (needs odometry).",
    ),
]
EveryK = Annotated[int, typer.Option(min=1, metavar="K", help="Else present every k-th scan.")]
TimeBaseOpt = Annotated[
    TimeBase,
    typer.Option(
        "--time-base",
        help="Unit of the --tau-* options (converted with --rate-hz, or --every-m / the odometry).",
    ),
]
RateHz = Annotated[
    float | None,
    typer.Option(
        "--rate-hz",
        metavar="HZ",
        help="Presentations per second (default: measured from the times).",
    ),
]
TauWinner = Annotated[float | None, tau_option("tau_winner", "Winner's time constant")]
TauNeighbour = Annotated[float | None, tau_option("tau_neighbour", "Neighbours' time constant")]
TauRecover = Annotated[
    float | None, tau_option("tau_recover", "Forgetting (recovery) time constant")
]
Model = Annotated[
    ModelChoice | None,
    typer.Option(
        help="Model of a fresh run: som (the paper's map) or gwr (grows when required); "
        "a saved one (--state) keeps its own. [default: the --preset's]",
        show_default=False,
        rich_help_panel=MAP_PANEL,
    ),
]
Novelty = Annotated[
    NoveltyChoice | None,
    typer.Option(
        help="Readout: efficacy (the paper's: the winner's habituation), mismatch (how "
        "badly the winner matches), combined (novel when either says so), nearer or farther "
        "(what appeared in front of a sensor, or went away), range (either side, the larger), "
        "range-combined (range or habituation). [default: the --preset's]",
        show_default=False,
        rich_help_panel=MAP_PANEL,
    ),
]
Preset = Annotated[
    PresetChoice,
    typer.Option(
        help="paper: the paper's filter (a SOM read by its efficacy); detect: the configuration "
        "that detects best in habsom benchmark (a GWR read by the range readout). --model "
        "and --novelty override it.",
        rich_help_panel=MAP_PANEL,
    ),
]
PAPER = PresetChoice(defaults.PRESET)
DelayFormChoice = Enum("DelayFormChoice", {k: k for k in FORMS}, type=str)  # type: ignore[misc]
Delay = Annotated[
    int | None,
    typer.Option(
        "--delay",
        min=0,
        metavar="N",
        help="Learn each scan up to N presentations after scoring it, so that the scans of "
        "something new are scored before their neighbours are learned (docs/streaming.md); "
        "0: at once. A saved model (--state) keeps its own. [default: the --preset's: "
        + ", ".join(f"{k} {v.get('delay', 0):g}" for k, v in defaults.PRESETS.items())
        + "]",
        show_default=False,
        rich_help_panel=MAP_PANEL,
    ),
]
DelayFormOpt = Annotated[
    DelayFormChoice | None,
    typer.Option(
        "--delay-form",
        help="How scans wait with --delay: hold (learning stops while the scans are above "
        "the alarm level, at most N), defer (a scan above it waits N, the others are "
        "learned at once), rolling (every scan waits N), block (blocks of N+1 learned "
        "together). "
        f"[default: {DEFAULT_FORM}]",
        show_default=False,
        rich_help_panel=MAP_PANEL,
    ),
]
Seed = Annotated[int, typer.Option(metavar="N", help="Seed of a fresh filter's weights.")]
Learn = Annotated[bool, typer.Option("--learn/--no-learn", help="Learn while scoring.")]
Forget = Annotated[bool, typer.Option("--forget/--no-forget", help="Let unused units recover.")]
Hidden = Annotated[float | None, typer.Option(hidden=True)]
MaybePath = Path | None


#: Parameters of the commands named as the options of ScoreConfig.
_SAME_NAME = frozenset(
    [
        "odom_topic",
        "sectors",
        "time_column",
        "ring",
        "every_k",
        "time_base",
        "tau_winner",
        "tau_neighbour",
        "tau_recover",
        "rows",
        "cols",
        "state",
        "seed",
        "learn",
        "forget",
        "threshold",
        "copy_topics",
        "plot",
        "save",
    ]
)


def run_config(p: dict[str, Any], **extra: Any) -> Any:
    """The :class:`~habsom.pipeline.ScoreConfig` of a command's parameters ``p`` (its
    ``locals()``), for the options it has; ``extra`` set on top."""
    from habsom.pipeline import ScoreConfig

    kw: dict[str, Any] = {k: v for k, v in p.items() if k in _SAME_NAME}
    if "fmt" in p:
        kw["fmt"] = p["fmt"].value
    if "topic" in p or "scan_topic" in p:
        kw["topics"] = tuple(p.get("topic") or p.get("scan_topic") or ())
    if "range_columns" in p:
        kw["range_columns"] = tuple(p["range_columns"] or ())
    if p.get("ranges") is not None:
        kw["kind"] = "ranges" if p["ranges"] else "inputs"
    kw["every_m"] = pick(p.get("every_m"), p.get("every_alias"), "--every-m", "--every")
    kw["rate"] = pick(p.get("rate_hz"), p.get("rate_alias"), "--rate-hz", "--rate")
    max_range = pick(p.get("max_range_m"), p.get("max_range_alias"), "--max-range-m", "--max-range")
    if max_range is not None:
        kw["max_range"] = max_range
    preset = defaults.PRESETS[p["preset"].value if p.get("preset") else defaults.PRESET]
    if kw.get("threshold", 0.0) is None:
        kw["threshold"] = preset["threshold"]
    if "model" in p:
        kw["model"] = p["model"].value if p["model"] is not None else preset["model"]
    if p.get("novelty") is not None:
        kw["novelty"] = p["novelty"].value
    elif "preset" in p and p["preset"].value != defaults.PRESET:
        kw["novelty"] = preset["novelty"]
    kw.update(_delay(p, preset))
    given = {k: p.get(k) for k in ("eta", "eta_neighbour", "radius", "alpha", "y0")}
    kw["model_params"] = model_params(kw.get("model", defaults.MODEL), p.get("param"), **given)
    kw.update(place_config(p))
    kw.update(extra)
    return ScoreConfig(**kw)


def _delay(p: dict[str, Any], preset: dict[str, Any]) -> dict[str, Any]:
    """The delay and its form: given, else the preset's (``None``: neither; a saved model
    then keeps its own)."""
    if "delay" not in p:
        return {}
    form = p.get("delay_form")
    if p["delay"] is not None:
        return {"delay": p["delay"], "delay_form": None if form is None else form.value}
    return {
        "delay": preset.get("delay"),
        "delay_form": form.value if form is not None else preset.get("delay_form"),
    }


# ---------------------------------------------------------------- model parameters (--param)
#: ``--param NAME=VALUE`` (repeatable): any hyper-parameter of the chosen model, read and
#: type-checked against that model's table (:mod:`habsom.core.params`).
ModelParams = Annotated[
    list[str] | None,
    typer.Option(
        "--param",
        metavar="NAME=VALUE",
        help="A hyper-parameter of --model's model, checked against its table (repeatable; "
        "e.g. --model gwr --param max_nodes=200 --param activity_threshold=auto). "
        "docs/filter.md and docs/gwr.md list them.",
        rich_help_panel=MAP_PANEL,
    ),
]


def model_params(model: str, items: list[str] | None, **flags: Any) -> dict[str, Any]:
    """The hyper-parameters of ``model`` given as ``--param NAME=VALUE`` items and as the
    model's own flags (``flags``: their values, ``None`` when not given).

    Raises
    ------
    typer.BadParameter
        A malformed item, a name not in the model's table, a value it does not accept, a
        parameter fixed when the model is made, or one given twice.
    """
    from habsom.core.params import by_name
    from habsom.errors import HabsomError
    from habsom.models.registry import model_class

    try:
        table = model_class(model).PARAMS
    except HabsomError as exc:
        raise typer.BadParameter(str(exc), param_hint="--model") from None
    known = by_name(table)
    out = filter_params(**flags)
    foreign = [k for k in out if k not in known]
    if foreign:
        flag = ", ".join(f"--{k.replace('_', '-')}" for k in foreign)
        raise typer.BadParameter(f"{flag}: not a parameter of the {model!r} model")

    def not_fixed(name: str) -> None:
        if known[name].fixed:
            raise typer.BadParameter(
                f"{name} is set when the model is made (its own option: "
                f"--{name.replace('_', '-')})",
                param_hint="--param",
            )

    return name_values(table, items, "--param", out, check=not_fixed)


def name_values(
    table: Any,
    items: list[str] | None,
    hint: str,
    out: dict[str, Any],
    check: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """``out`` with each ``NAME=VALUE`` of ``items`` parsed against ``table`` (each name
    passed to ``check`` first, when given); a malformed item, one the table refuses or a
    name given twice is a :class:`typer.BadParameter` for option ``hint``."""
    from habsom.core.params import parse
    from habsom.errors import HabsomError

    for item in items or ():
        try:
            name, value = parse(table, item)
        except HabsomError as exc:
            raise typer.BadParameter(str(exc), param_hint=hint) from None
        if check is not None:
            check(name)
        if name in out:
            raise typer.BadParameter(f"{name} given twice", param_hint=hint)
        out[name] = value
    return out


# ---------------------------------------------------------------- novelty at this place (--place)
# Declared once and added to a command by :func:`place_options` (``habsom score``, ``live``).
import contextvars  # noqa: E402
import functools  # noqa: E402
import typing  # noqa: E402
from collections.abc import Callable  # noqa: E402

from habsom.core.place import PLACE_PARAMS  # noqa: E402
from habsom.core.place_novelty import COMBINATIONS  # noqa: E402
from habsom.pipeline.place import OWN_PARAMS, PLACE_CHOICES, PlaceOptions  # noqa: E402

PLACE_PANEL = "Novelty at this place"
PlaceChoice = Enum("PlaceChoice", {k: k for k in PLACE_CHOICES}, type=str)  # type: ignore[misc]
CombineChoice = Enum("CombineChoice", {k: k for k in COMBINATIONS}, type=str)  # type: ignore[misc]
_PLACE_TABLE = {p.name: p for p in PLACE_PARAMS}
_PLACE_DEFAULTS = PlaceOptions()

Place = Annotated[
    PlaceChoice,
    typer.Option(
        "--place",
        help="Read novelty at this place too, from the log's odometry: distance (metres "
        "along the route, the output's distance_m: repeated passes) or pose (x, y and the "
        "direction of travel: a robot that loops). The novelty is then the scan readout "
        "combined with the place readout (--place-combine) and the output gains the "
        "scan_novelty and place_novelty columns; a state file keeps the place memory with "
        "the model. Without odometry: a warning, and the scan readout alone.",
        rich_help_panel=PLACE_PANEL,
    ),
]
PlaceTolerance = Annotated[
    str,
    typer.Option(
        "--place-tolerance",
        metavar="M|auto",
        help=f"With --place: {_PLACE_TABLE['tolerance'].doc}.",
        rich_help_panel=PLACE_PANEL,
    ),
]
PlaceCombine = Annotated[
    CombineChoice,
    typer.Option(
        "--place-combine",
        help="With --place: noisy-or (novel where the scan is unlike anything seen or its "
        "winner is not what wins here), max (the larger), missing (what usually wins here did "
        "not), place (the place readout alone).",
        rich_help_panel=PLACE_PANEL,
    ),
]
PlaceParam = Annotated[
    list[str] | None,
    typer.Option(
        "--place-param",
        metavar="NAME=VALUE",
        help="With --place: another parameter of a fresh place memory (repeatable): "
        + "; ".join(f"{p.name}: {p.doc}" for p in PLACE_PARAMS if p.name not in OWN_PARAMS)
        + ".",
        rich_help_panel=PLACE_PANEL,
    ),
]
#: The place options: parameter name -> (annotation, default).
_PLACE_OPTIONS: dict[str, tuple[Any, Any]] = {
    "place": (Place, PlaceChoice(_PLACE_DEFAULTS.place)),
    "place_tolerance": (PlaceTolerance, str(_PLACE_DEFAULTS.place_tolerance)),
    "place_combine": (PlaceCombine, CombineChoice(_PLACE_DEFAULTS.place_combine)),
    "place_param": (PlaceParam, None),
}
_GIVEN_PLACE: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar(
    "habsom_place_options", default=None
)


def place_options(command: Callable[..., None]) -> Callable[..., None]:
    """``command`` with the place options too (``--place``, ``--place-tolerance``,
    ``--place-combine``, ``--place-param``): the values given reach :func:`run_config`
    while the command runs."""
    sig = inspect.signature(command)
    extra = [
        inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=d, annotation=a)
        for name, (a, d) in _PLACE_OPTIONS.items()
    ]

    @functools.wraps(command)
    def with_place(*args: Any, **kw: Any) -> None:
        given = {name: kw.pop(name, d) for name, (_, d) in _PLACE_OPTIONS.items()}
        token = _GIVEN_PLACE.set(given)
        try:
            command(*args, **kw)
        finally:
            _GIVEN_PLACE.reset(token)

    hints = typing.get_type_hints(command, include_extras=True)
    with_place.__annotations__ = hints | {n: a for n, (a, _) in _PLACE_OPTIONS.items()}
    with_place.__signature__ = sig.replace(  # type: ignore[attr-defined]
        parameters=[*sig.parameters.values(), *extra]
    )
    return with_place


def place_config(p: dict[str, Any]) -> dict[str, Any]:
    """The :class:`~habsom.pipeline.place.PlaceOptions` keywords of the place options in
    ``p`` (else those given to the running command; none: place off).

    Raises
    ------
    typer.BadParameter
        A tolerance that is not a distance or ``auto``, or a bad ``--place-param``.
    """
    from habsom.errors import HabsomError

    given = p if "place" in p else _GIVEN_PLACE.get()
    if not given or given["place"] is None or given["place"].value == "off":
        return {}
    try:
        tolerance = _PLACE_TABLE["tolerance"].parse(str(given["place_tolerance"]).strip())
    except HabsomError as exc:
        raise typer.BadParameter(str(exc), param_hint="--place-tolerance") from None
    table = [q for q in PLACE_PARAMS if q.name not in OWN_PARAMS]
    params = name_values(table, given.get("place_param"), "--place-param", {})
    return {
        "place": given["place"].value,
        "place_tolerance": tolerance,
        "place_combine": given["place_combine"].value,
        "place_params": params,
    }
