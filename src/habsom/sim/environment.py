"""Environments: walls, surfaces, named features, a start pose and a behaviour, from TOML.

The file format is documented in ``docs/simulator.md``; the shipped environments live in
``habsom/sim/environments/`` (``A``, ``B``, ``A*`` and ``control``). In short::

    name = "my corridor"
    [robot]                   # how the robot moves
    behaviour = "wall_follow" # or "route" (then: route = [[x, y], ...])
    side = "right"            # the wall followed
    distance_m = 0.45         # from the robot's centre to the wall
    [start]
    x_m = 0.5
    y_m = 0.45
    heading_deg = 0.0
    jitter_along_m = 0.3      # uniform random offsets of the start pose (half-widths)
    jitter_across_m = 0.03
    jitter_heading_deg = 2.0
    [surfaces.breezeblock]
    critical_angle_deg = 30.0
    [[walls]]                 # a polyline; free space on its `free_side`
    surface = "breezeblock"
    height_m = 2.5
    free_side = "left"        # looking along the points in order
    closed = false
    points = [[0.0, 0.0], [10.0, 0.0]]
    feature = "door_1"        # optional: the whole wall belongs to this feature
    [[features]]              # reflectors inside `extent` carry the feature's name
    name = "door_1"
    kind = "door"
    extent = [3.0, -0.2, 3.9, 0.01]   # x_min, y_min, x_max, y_max
    surface = "wood"          # optional: the surface of the walls inside the extent
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np

from habsom.sim.errors import EnvironmentFileError

__all__ = [
    "SHIPPED",
    "Behaviour",
    "Environment",
    "Feature",
    "Start",
    "Surface",
    "Wall",
    "load_environment",
]

#: Deepest nesting of arrays and inline tables read (an environment needs 3: points).
MAX_DEPTH = 32
#: Most wall vertices in one environment (the shipped corridors have under 100); each
#: vertex is ray-cast at every scan, so a trial's time grows with them.
MAX_VERTICES = 20_000
#: Largest environment file read (bytes of text).
MAX_BYTES = 8 * 2**20

#: Shipped environments: name -> file in ``habsom/sim/environments/``.
SHIPPED = {"A": "A.toml", "B": "B.toml", "A*": "A_star.toml", "control": "control.toml"}

Side = Literal["left", "right"]


@dataclass(frozen=True)
class Surface:
    """A wall material: its critical angle of incidence (degrees) for sonar echoes."""

    name: str
    critical_angle_deg: float


@dataclass(frozen=True)
class Wall:
    """A polyline of wall faces with free space on ``free_side`` (looking along the points).

    ``feature`` names a feature the whole wall belongs to (a box, a door leaf), whatever the
    extents say.
    """

    points: tuple[tuple[float, float], ...]
    surface: str
    height_m: float
    free_side: Side = "left"
    closed: bool = False
    feature: str | None = None


@dataclass(frozen=True)
class Feature:
    """A named feature; wall faces and corners inside ``extent`` belong to it."""

    name: str
    kind: str
    extent: tuple[float, float, float, float]
    surface: str | None = None

    def contains(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` lies in the extent (edges included)."""
        x0, y0, x1, y1 = self.extent
        return x0 <= x <= x1 and y0 <= y <= y1


@dataclass(frozen=True)
class Start:
    """The nominal start pose and the half-widths of its uniform random offsets."""

    x_m: float
    y_m: float
    heading_rad: float
    jitter_along_m: float = 0.0
    jitter_across_m: float = 0.0
    jitter_heading_rad: float = 0.0


@dataclass(frozen=True)
class Behaviour:
    """How the robot moves: follow a wall (``side``, ``distance_m``) or drive a route."""

    mode: Literal["wall_follow", "route"] = "wall_follow"
    side: Side = "right"
    distance_m: float = 0.45
    route: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Environment:
    """A 2D world for the simulated robot. Build with :func:`load_environment`.

    Attributes
    ----------
    name : str
    description : str
    walls : tuple of Wall
    surfaces : dict of str to Surface
    feature_list : tuple of Feature
        In file order; a reflector inside several extents belongs to the first.
    start : Start
    behaviour : Behaviour
    source : str
        Where the environment was read from.
    """

    name: str
    walls: tuple[Wall, ...]
    surfaces: dict[str, Surface]
    feature_list: tuple[Feature, ...]
    start: Start
    behaviour: Behaviour
    description: str = ""
    source: str = ""

    @property
    def features(self) -> dict[str, str]:
        """Feature name -> kind (``"door"``, ``"crack"``, ``"open_door"``, ``"box"``, ...)."""
        return {f.name: f.kind for f in self.feature_list}

    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of all walls."""
        xs = [p[0] for w in self.walls for p in w.points]
        ys = [p[1] for w in self.walls for p in w.points]
        return min(xs), min(ys), max(xs), max(ys)


def load_environment(name_or_path: str | os.PathLike[str]) -> Environment:
    """Load a shipped environment by name (``"A"``, ``"B"``, ``"A*"``, ``"control"``) or a file.

    Raises
    ------
    EnvironmentFileError
        Unknown name, missing or unreadable file, malformed TOML or a bad value (named).
    """
    key = str(name_or_path)
    if key in SHIPPED:
        text = resources.files("habsom.sim.environments").joinpath(SHIPPED[key]).read_text("utf-8")
        return parse_environment(text, source=f"habsom:{SHIPPED[key]}")
    path = Path(name_or_path)
    if path.suffix.lower() != ".toml" and not path.exists():
        raise EnvironmentFileError(
            f"unknown environment {key!r}: use one of {', '.join(SHIPPED)} or a .toml file"
        )
    try:
        if path.is_file() and path.stat().st_size > MAX_BYTES:
            raise EnvironmentFileError(_too_big(str(path), path.stat().st_size))
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise EnvironmentFileError(f"{path}: cannot read environment file ({exc})") from None
    return parse_environment(text, source=str(path))


def parse_environment(text: str, *, source: str = "<string>") -> Environment:
    """Build an :class:`Environment` from TOML text (see the module docstring)."""
    _check_depth(text, source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise EnvironmentFileError(f"{source}: malformed TOML ({exc})") from None
    except RecursionError:
        raise EnvironmentFileError(f"{source}: nested too deeply to read") from None
    r = _Reader(doc, source)
    surfaces = _surfaces(r)
    features = _features(r, surfaces)
    walls = _walls(r, surfaces, {f.name for f in features})
    start = _start(r)
    behaviour = _behaviour(r)
    known = {"name", "description", "robot", "start", "surfaces", "walls", "features"}
    extra = sorted(set(doc) - known)
    if extra:
        raise EnvironmentFileError(f"{source}: unknown top-level key(s) {extra}")
    return Environment(
        name=r.string(doc, "name", "name"),
        description=str(doc.get("description", "")),
        walls=walls,
        surfaces=surfaces,
        feature_list=features,
        start=start,
        behaviour=behaviour,
        source=source,
    )


_STRINGS_AND_COMMENTS = re.compile(
    r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'|#[^\n]*'
)


def _too_big(source: str, size: int) -> str:
    return (
        f"{source}: {size / 2**20:.1f} MiB, over the limit of {MAX_BYTES / 2**20:.0f} MiB for "
        "an environment (habsom.sim.environment.MAX_BYTES)"
    )


#: A run of dotted key parts (bare words, or a quoted part, which the scan reads as NUL).
_DOTTED = re.compile(r"[A-Za-z0-9_\-\0]+(?:[ \t]*\.[ \t]*[A-Za-z0-9_\-\0]+)+")


def _check_depth(text: str, source: str) -> None:
    """Refuse a text over :data:`MAX_BYTES`, or nested deeper than :data:`MAX_DEPTH` (before
    parsing: the parser recurses once per level, and walks a dotted key's parts for each).

    A level is an array or an inline table opened, or a dot of a dotted key (``a.b.c = 1``
    nests two tables below where it stands; a float's point counts too, which errs by one
    level on the safe side)."""
    if len(text) > MAX_BYTES:
        raise EnvironmentFileError(_too_big(source, len(text)))
    bare = _STRINGS_AND_COMMENTS.sub(
        lambda m: ("\n" * m.group().count("\n")) or ("" if m.group()[0] == "#" else "\0"), text
    )
    b = np.frombuffer(bare.encode("utf-32-le", "replace"), dtype=np.uint32)  # a character each
    step = np.isin(b, (0x5B, 0x7B)).astype(np.int64) - np.isin(b, (0x5D, 0x7D))
    depth = np.cumsum(step)
    if depth.size and depth.max() > MAX_DEPTH:
        _too_deep(source, b, int(np.argmax(depth > MAX_DEPTH)))
    deepest = int(depth.max()) if depth.size else 0
    for run in _DOTTED.finditer(bare):
        dots = run.group().count(".")
        if deepest + dots > MAX_DEPTH and int(depth[run.start()]) + dots > MAX_DEPTH:
            _too_deep(source, b, run.start())


def _too_deep(source: str, b: np.ndarray, at: int) -> None:
    line = int(np.count_nonzero(b[:at] == 0x0A)) + 1
    raise EnvironmentFileError(
        f"{source}: line {line}: arrays, tables or dotted keys nested deeper than {MAX_DEPTH}"
        " levels (habsom.sim.environment.MAX_DEPTH)"
    )


class _Reader:
    """Typed access to a parsed TOML document, with errors naming the file and the key."""

    def __init__(self, doc: dict[str, Any], source: str) -> None:
        self.doc = doc
        self.source = source

    def fail(self, where: str, msg: str) -> EnvironmentFileError:
        return EnvironmentFileError(f"{self.source}: {where}: {msg}")

    def table(self, d: dict[str, Any], key: str, where: str) -> dict[str, Any]:
        v = d.get(key, {})
        if not isinstance(v, dict):
            raise self.fail(where, "must be a table")
        return v

    def string(self, d: dict[str, Any], key: str, where: str, default: str | None = None) -> str:
        v = d.get(key, default)
        if not isinstance(v, str) or not v:
            raise self.fail(where, f"{key!r} must be a non-empty string")
        return v

    def number(
        self,
        d: dict[str, Any],
        key: str,
        where: str,
        default: float | None = None,
        *,
        min_value: float | None = None,
    ) -> float:
        v = d.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(where, f"{key!r} must be a finite number, got {v!r}")
        if min_value is not None and v < min_value:
            raise self.fail(where, f"{key!r}={v!r} must be >= {min_value}")
        return float(v)

    def points(self, v: Any, where: str, min_len: int) -> tuple[tuple[float, float], ...]:
        if not isinstance(v, list) or len(v) < min_len:
            raise self.fail(where, f"must be a list of at least {min_len} [x, y] points")
        out = []
        for i, p in enumerate(v):
            ok = isinstance(p, list) and len(p) == 2
            ok = ok and all(
                isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c)
                for c in p
            )
            if not ok:
                raise self.fail(where, f"point {i} must be [x, y] of finite numbers, got {p!r}")
            out.append((float(p[0]), float(p[1])))
        return tuple(out)

    def check_keys(self, d: dict[str, Any], allowed: set[str], where: str) -> None:
        extra = sorted(set(d) - allowed)
        if extra:
            raise self.fail(where, f"unknown key(s) {extra}; allowed: {sorted(allowed)}")


def _surfaces(r: _Reader) -> dict[str, Surface]:
    out: dict[str, Surface] = {}
    for name, spec in r.table(r.doc, "surfaces", "[surfaces]").items():
        where = f"[surfaces.{name}]"
        if not isinstance(spec, dict):
            raise r.fail(where, "must be a table")
        r.check_keys(spec, {"critical_angle_deg", "description"}, where)
        crit = r.number(spec, "critical_angle_deg", where, min_value=0.0)
        if crit > 90.0:
            raise r.fail(where, f"critical_angle_deg={crit} must be <= 90")
        out[name] = Surface(name, crit)
    if not out:
        raise r.fail("[surfaces]", "define at least one surface")
    return out


def _surface_name(r: _Reader, d: dict[str, Any], where: str, surfaces: dict[str, Surface]) -> str:
    s = r.string(d, "surface", where)
    if s not in surfaces:
        raise r.fail(where, f"unknown surface {s!r}; defined: {sorted(surfaces)}")
    return s


def _walls(r: _Reader, surfaces: dict[str, Surface], features: set[str]) -> tuple[Wall, ...]:
    raw = r.doc.get("walls")
    if not isinstance(raw, list) or not raw:
        raise r.fail("[[walls]]", "define at least one wall")
    vertices = sum(len(w.get("points") or ()) for w in raw if isinstance(w, dict))
    if vertices > MAX_VERTICES:
        raise r.fail(
            "[[walls]]",
            f"{vertices} vertices, over the limit of {MAX_VERTICES} "
            "(habsom.sim.environment.MAX_VERTICES: every vertex is ray-cast at every scan)",
        )
    out = []
    for i, w in enumerate(raw):
        where = f"walls[{i}]"
        if not isinstance(w, dict):
            raise r.fail(where, "must be a table")
        r.check_keys(
            w, {"surface", "height_m", "free_side", "closed", "points", "name", "feature"}, where
        )
        side = w.get("free_side", "left")
        if side not in ("left", "right"):
            raise r.fail(where, f"free_side={side!r} must be 'left' or 'right'")
        closed = w.get("closed", False)
        if not isinstance(closed, bool):
            raise r.fail(where, f"closed={closed!r} must be true or false")
        pts = r.points(w.get("points"), f"{where}.points", 3 if closed else 2)
        for a, b in zip(pts, pts[1:] + ((pts[0],) if closed else ()), strict=False):
            if a == b:
                raise r.fail(f"{where}.points", f"repeated point {list(a)}")
        feature = w.get("feature")
        if feature is not None and feature not in features:
            raise r.fail(where, f"unknown feature {feature!r}; defined: {sorted(features)}")
        out.append(
            Wall(
                points=pts,
                surface=_surface_name(r, w, where, surfaces),
                height_m=r.number(w, "height_m", where, min_value=0.0),
                free_side=side,
                closed=closed,
                feature=feature,
            )
        )
    return tuple(out)


def _features(r: _Reader, surfaces: dict[str, Surface]) -> tuple[Feature, ...]:
    raw = r.doc.get("features", [])
    if not isinstance(raw, list):
        raise r.fail("[[features]]", "must be an array of tables")
    out: list[Feature] = []
    for i, f in enumerate(raw):
        where = f"features[{i}]"
        if not isinstance(f, dict):
            raise r.fail(where, "must be a table")
        r.check_keys(f, {"name", "kind", "extent", "surface", "description"}, where)
        name = r.string(f, "name", where)
        if name in {g.name for g in out}:
            raise r.fail(where, f"duplicate feature name {name!r}")
        if ";" in name:
            raise r.fail(where, f"feature name {name!r} must not contain ';'")
        ext = f.get("extent")
        if not (
            isinstance(ext, list)
            and len(ext) == 4
            and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in ext)
            and all(math.isfinite(c) for c in ext)
            and ext[0] <= ext[2]
            and ext[1] <= ext[3]
        ):
            raise r.fail(where, f"extent must be [x_min, y_min, x_max, y_max], got {ext!r}")
        x0, y0, x1, y1 = (float(c) for c in ext)
        surface = _surface_name(r, f, where, surfaces) if "surface" in f else None
        out.append(Feature(name, r.string(f, "kind", where), (x0, y0, x1, y1), surface))
    return tuple(out)


def _start(r: _Reader) -> Start:
    s = r.table(r.doc, "start", "[start]")
    where = "[start]"
    r.check_keys(
        s,
        {"x_m", "y_m", "heading_deg", "jitter_along_m", "jitter_across_m", "jitter_heading_deg"},
        where,
    )
    return Start(
        x_m=r.number(s, "x_m", where),
        y_m=r.number(s, "y_m", where),
        heading_rad=math.radians(r.number(s, "heading_deg", where, 0.0)),
        jitter_along_m=r.number(s, "jitter_along_m", where, 0.0, min_value=0.0),
        jitter_across_m=r.number(s, "jitter_across_m", where, 0.0, min_value=0.0),
        jitter_heading_rad=math.radians(
            r.number(s, "jitter_heading_deg", where, 0.0, min_value=0.0)
        ),
    )


def _behaviour(r: _Reader) -> Behaviour:
    b = r.table(r.doc, "robot", "[robot]")
    where = "[robot]"
    r.check_keys(b, {"behaviour", "side", "distance_m", "route"}, where)
    mode = b.get("behaviour", "wall_follow")
    if mode not in ("wall_follow", "route"):
        raise r.fail(where, f"behaviour={mode!r} must be 'wall_follow' or 'route'")
    side = b.get("side", "right")
    if side not in ("left", "right"):
        raise r.fail(where, f"side={side!r} must be 'left' or 'right'")
    route: tuple[tuple[float, float], ...] = ()
    if mode == "route":
        route = r.points(b.get("route"), f"{where}.route", 2)
    return Behaviour(
        mode=mode,
        side=side,
        distance_m=r.number(b, "distance_m", where, 0.45, min_value=0.0),
        route=route,
    )
