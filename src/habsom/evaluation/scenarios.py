"""Labelled scenarios: a learning phase, a test phase and a ground-truth label per test scan.

Every scenario is built from one integer seed (same seed, same scans, same labels). Labels
never come from a detector:

- simulator scenarios label a test scan novel when a sonar echoed from a feature that the
  learning environment does not have (a feature is "the same" when its kind, surface and
  extent are; corridor B's doors are inset 15 cm, not 5 cm, so they are new);
- real-data scenarios label a scan novel when the obstacle added to it changed one of its
  inputs (:func:`inject_obstacles`).

The five scenarios (:data:`SCENARIOS`):

``object``
    learn corridor A (three passes), test "A plus an object" (two passes): a cardboard box
    at sonar height against the left-hand wall (``habsom/sim/environments/A_object.toml``).
``door``
    learn A, test A* (door_2 standing open onto an office).
``corridor``
    learn A, test corridor B (doors inset 15 cm, no crack).
``uci``
    the UCI wall-following robot (24 real sonars, four laps of one room): learn laps 1-3
    (the first three quarters of the log), test lap 4 with obstacles added.
``laser``
    the real Hokuyo LaserScan bag in ``data/`` (16 sectors): learn its first 60%, test the
    rest with obstacles added.
"""

from __future__ import annotations

import itertools
import math
import os
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.evaluation.errors import EvaluationError, ScenarioUnavailableError
from habsom.preprocessing import DEFAULT_MAX_RANGE, ranges_to_inputs

__all__ = [
    "OBJECT_ENVIRONMENT",
    "SCENARIOS",
    "Injection",
    "Scenario",
    "build_scenario",
    "data_dir",
    "inject_obstacles",
    "laser_scenario",
    "load_object_environment",
    "novel_features",
    "scenario_seed",
    "sim_scenario",
    "uci_scenario",
]

#: The "A plus an object" environment file, beside the simulator's shipped environments.
OBJECT_ENVIRONMENT = "A_object.toml"
UCI_FILE = Path("uci-wall-following") / "sensor_readings_24.data"
LASER_FILE = Path("ros-laserscan") / "scan_tools_demo_big.bag"


@dataclass(frozen=True)
class Scenario:
    """One labelled scenario, ready for any detector.

    Attributes
    ----------
    name : str
        Scenario key (``"object"``, ``"door"``, ...).
    seed : int
    description : str
    learn : ndarray of float64, shape (n_learn, d)
        The learning phase, in time order (filter inputs in ``[0, 1]``).
    test : ndarray of float64, shape (n_test, d)
        The test phase, in time order.
    labels : ndarray of bool, shape (n_test,)
        Ground truth: ``True`` where the test scan holds something the learning phase did not.
    position : ndarray of float64, shape (n_test,)
        Where each test scan was taken: distance travelled (m) where the source knows it,
        else the scan's index.
    position_unit : {"m", "scan"}
    segments : tuple of int
        Index of the first scan of each separate run of the test phase (``(0,)`` for one
        run); events never span two runs.
    label_source : str
        What the labels come from, in words.
    learn_segments : tuple of int
        Index of the first scan of each run (pass, lap) of the learning phase.
    """

    name: str
    seed: int
    description: str
    learn: NDArray[np.float64]
    test: NDArray[np.float64]
    labels: NDArray[np.bool_]
    position: NDArray[np.float64]
    position_unit: str
    segments: tuple[int, ...]
    label_source: str
    learn_segments: tuple[int, ...] = (0,)

    def __post_init__(self) -> None:
        n = self.test.shape[0]
        if self.learn.ndim != 2 or self.test.ndim != 2 or self.learn.shape[1] != self.test.shape[1]:
            raise EvaluationError(
                f"scenario {self.name!r}: learn {self.learn.shape} and test {self.test.shape} "
                "must be 2-d with the same number of inputs"
            )
        if self.labels.shape != (n,) or self.position.shape != (n,):
            raise EvaluationError(
                f"scenario {self.name!r}: labels and positions must have {n} rows"
            )

    @property
    def calibration_start(self) -> int:
        """First scan of the learning phase's calibration part: its last run, when it has
        several, else its last third. Alarm thresholds come from scores of these scans, by a
        model that learned only the scans before them."""
        if len(self.learn_segments) > 1:
            return self.learn_segments[-1]
        return (2 * len(self.learn)) // 3

    @property
    def metres(self) -> bool:
        """Whether :attr:`position` is a distance in metres (false alarms per 10 m apply)."""
        return self.position_unit == "m"

    def events(self, merge: int = 5) -> list[tuple[int, int]]:
        """Runs ``[start, stop)`` of labelled test scans: one event each, split at segments.

        Runs closer than ``merge`` unlabelled scans are one event (a door seen, lost for a
        scan or two, seen again is one door).
        """
        out: list[tuple[int, int]] = []
        bounds = [*self.segments, len(self.labels)]
        for a, b in itertools.pairwise(bounds):
            lab = self.labels[a:b].astype(np.int8)
            edges = np.diff(np.concatenate([[0], lab, [0]]))
            starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
            runs: list[tuple[int, int]] = []
            for s, e in zip(starts, stops, strict=True):
                if runs and s - runs[-1][1] < merge:
                    runs[-1] = (runs[-1][0], int(e))
                else:
                    runs.append((int(s), int(e)))
            out.extend((a + s, a + e) for s, e in runs)
        return out


def scenario_seed(seed: int, stream: str, index: int = 0) -> int:
    """A stable 32-bit seed for item ``index`` of a named ``stream`` of scenario seed ``seed``.

    >>> scenario_seed(0, "learn", 0) == scenario_seed(0, "learn", 0) != scenario_seed(0, "learn", 1)
    True
    """
    ss = np.random.SeedSequence([int(seed), zlib.crc32(stream.encode()), int(index)])
    return int(ss.generate_state(1)[0])


# ---------------------------------------------------------------------------- simulator


def load_object_environment() -> Any:
    """Corridor A plus a box at sonar height (:data:`OBJECT_ENVIRONMENT`)."""
    from habsom.sim import parse_environment

    ref = resources.files("habsom.sim.environments").joinpath(OBJECT_ENVIRONMENT)
    return parse_environment(ref.read_text("utf-8"), source=f"habsom:{OBJECT_ENVIRONMENT}")


@lru_cache(maxsize=8)
def _environment(name: str) -> Any:
    from habsom.sim import load_environment

    return load_object_environment() if name == "A+object" else load_environment(name)


def novel_features(learned: Any, tested: Any) -> frozenset[str]:
    """Names of the features of ``tested`` that ``learned`` does not have.

    Two features are the same when kind, surface and extent (to the millimetre) agree, so a
    door inset 15 cm is not the door inset 5 cm that shares its name.

    >>> from habsom.sim import load_environment
    >>> sorted(novel_features(load_environment("A"), load_environment("A*")))
    ['box', 'door_2']
    """

    def key(f: Any) -> tuple[str, str | None, tuple[float, ...]]:
        return f.kind, f.surface, tuple(round(v, 3) for v in f.extent)

    known = {key(f) for f in learned.feature_list}
    return frozenset(f.name for f in tested.feature_list if key(f) not in known)


def sim_scenario(
    name: str,
    learn_env: str,
    test_env: str,
    seed: int,
    *,
    learn_passes: int = 3,
    test_passes: int = 2,
    length_m: float = 10.0,
) -> Scenario:
    """Learn ``learn_env`` in ``learn_passes`` passes, test ``test_passes`` passes of ``test_env``.

    Each pass is a :func:`habsom.sim.run_trial` of ``length_m`` with its own seed drawn from
    ``seed``; a test scan is novel when one of :func:`novel_features` echoed to a sonar.
    """
    from habsom.sim import run_trial

    le, te = _environment(learn_env), _environment(test_env)
    new = novel_features(le, te)
    learn = [
        run_trial(le, seed=scenario_seed(seed, f"{name}/learn", i), length_m=length_m).inputs
        for i in range(learn_passes)
    ]
    tests = [
        run_trial(te, seed=scenario_seed(seed, f"{name}/test", i), length_m=length_m)
        for i in range(test_passes)
    ]
    labels = np.array([any(f in new for f in lab) for t in tests for lab in t.labels])
    position = np.concatenate([t.distance_m + k * length_m for k, t in enumerate(tests)])
    starts = np.cumsum([0, *(len(t) for t in tests[:-1])])
    return Scenario(
        name=name,
        seed=seed,
        description=f"learn {learn_env} ({_passes(learn_passes)}), test {test_env} "
        f"({_passes(test_passes)} of {length_m:g} m)",
        learn=np.ascontiguousarray(np.concatenate(learn)),
        test=np.ascontiguousarray(np.concatenate([t.inputs for t in tests])),
        labels=labels,
        position=position,
        position_unit="m",
        segments=tuple(int(s) for s in starts),
        label_source=f"simulator: a sonar echoed from {', '.join(sorted(new))}",
        learn_segments=tuple(range(0, learn_passes * len(learn[0]), len(learn[0]))),
    )


def _passes(n: int) -> str:
    return f"{n} pass" if n == 1 else f"{n} passes"


# ---------------------------------------------------------------------------- injection


@dataclass(frozen=True)
class Injection:
    """How obstacles are added to real scans (every length in metres, angles in radians).

    An obstacle is a post of radius ``radius_m`` (by default 50 cm across, a person or a bin) that the robot passes on one side (left or
    right at random) at a lateral distance drawn from ``lateral_m``, during a window of
    consecutive scans: along the robot's heading it goes from ``reach_m`` ahead to
    ``reach_m`` behind, linearly over the window (the robot's speed is not recorded). A
    sensor whose beam (centre bearing +- ``half_beam``) overlaps the post's angular extent
    reads ``distance - radius_m`` where that is at least ``clear_m`` shorter than its reading
    (an obstacle too close to what the sensor already saw, a wall behind it, is not drawn),
    so every changed reading changed by ``clear_m`` or more.

    Attributes
    ----------
    events : int
        Obstacles (windows) in the test phase.
    window : tuple of int
        Smallest and largest window, in scans.
    lateral_m, reach_m, radius_m, clear_m : see above.
    half_beam : float
        Half the angle a sensor sees.
    """

    events: int = 8
    window: tuple[int, int] = (20, 60)
    lateral_m: tuple[float, float] = (0.3, 0.6)
    reach_m: float = 1.0
    radius_m: float = 0.25
    clear_m: float = 0.20
    half_beam: float = math.radians(7.5)


def _windows(n: int, inj: Injection, rng: np.random.Generator) -> list[tuple[int, int]]:
    """``inj.events`` non-overlapping windows in ``[0, n)``, at least one window apart."""
    lo, hi = inj.window
    lengths = rng.integers(lo, hi + 1, size=inj.events)
    gap = hi
    free = n - int(lengths.sum()) - gap * (inj.events + 1)
    if free < 0:
        raise EvaluationError(
            f"{inj.events} windows of {lo}-{hi} scans do not fit in {n} test scans; "
            "use fewer or shorter windows"
        )
    # Spread the slack at random between the gaps (a uniform composition).
    cuts = np.sort(rng.integers(0, free + 1, size=inj.events))
    extra = np.diff(np.concatenate([[0], cuts]))
    out, pos = [], 0
    for k in range(inj.events):
        pos += gap + int(extra[k])
        out.append((pos, pos + int(lengths[k])))
        pos += int(lengths[k])
    return out


def inject_obstacles(
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64],
    seed: int,
    injection: Injection | None = None,
    *,
    max_range: float = DEFAULT_MAX_RANGE,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[tuple[int, int]]]:
    """Add obstacles to real range scans; return the new ranges, labels and windows.

    Parameters
    ----------
    ranges : ndarray, shape (n, k)
        Ranges in metres (``inf`` or anything beyond ``max_range`` = no echo).
    angles : ndarray, shape (k,)
        Bearing of each sensor (rad, counter-clockwise from the robot's front).
    seed : int
        Draws the windows, the side and the lateral distance of each obstacle.
    injection : Injection, optional
        The obstacle model (defaults: :class:`Injection`).
    max_range : float, default=4.0
        A scan is labelled novel when the obstacle changed one of its inputs
        (``habsom.ranges_to_inputs(ranges, max_range)``).

    Returns
    -------
    ranges : ndarray, shape (n, k)
    labels : ndarray of bool, shape (n,)
    windows : list of (start, stop)

    Examples
    --------
    >>> r = np.full((400, 16), 3.0)
    >>> a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    >>> new, lab, win = inject_obstacles(r, a, seed=0, injection=Injection(events=2))
    >>> len(win), bool(lab.any()), bool((new <= r).all())
    (2, True, True)
    """
    inj = injection or Injection()
    R = np.array(ranges, dtype=np.float64, copy=True)
    if R.ndim != 2 or angles.shape != (R.shape[1],):
        raise EvaluationError(f"ranges {R.shape} and angles {angles.shape} do not match")
    rng = np.random.default_rng(seed)
    windows = _windows(R.shape[0], inj, rng)
    for a, b in windows:
        side = 1.0 if rng.random() < 0.5 else -1.0
        lateral = rng.uniform(*inj.lateral_m)
        along = np.linspace(inj.reach_m, -inj.reach_m, b - a)
        dist = np.hypot(along, lateral)
        bearing = side * np.arctan2(lateral, along)
        spread = np.arcsin(np.minimum(inj.radius_m / dist, 1.0)) + inj.half_beam
        diff = np.angle(np.exp(1j * (angles[None, :] - bearing[:, None])))
        hit = np.abs(diff) <= spread[:, None]
        block = R[a:b]
        seen = (dist - inj.radius_m)[:, None]
        R[a:b] = np.where(hit & (seen <= block - inj.clear_m), seen, block)
    before = ranges_to_inputs(np.asarray(ranges, dtype=np.float64), max_range)
    labels = np.any(ranges_to_inputs(R, max_range) != before, axis=1)
    return R, labels, windows


# ---------------------------------------------------------------------------- real data


def data_dir(explicit: str | os.PathLike[str] | None = None) -> Path:
    """The folder holding the repository's ``data/`` sets.

    ``explicit`` when given; else ``$HABSOM_DATA``; else the ``data/`` folder of the source
    tree habsom runs from (an editable install or a clone); else ``./data``.
    """
    if explicit is not None:
        return Path(explicit)
    env = os.environ.get("HABSOM_DATA")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parents[3] / "data"
    return here if here.is_dir() else Path("data")


def _real_log(path: Path, fmt: str) -> Any:
    from habsom.io import ReadOptions, read_log

    if not path.is_file():
        raise ScenarioUnavailableError(
            f"{path} not found (give the data folder, or set HABSOM_DATA)"
        )
    try:
        return read_log(path, fmt, ReadOptions(sectors=16))
    except ImportError as exc:
        raise ScenarioUnavailableError(str(exc)) from None


@lru_cache(maxsize=4)
def _cached_log(path: Path, fmt: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    log = _real_log(path, fmt)
    values = np.asarray(log.values, dtype=np.float64)
    values = np.where(np.isfinite(values) & (values > 0), values, np.inf)
    angles = log.angles
    if angles is None:
        angles = np.linspace(0.0, 2 * np.pi, values.shape[1], endpoint=False)
    return values, np.asarray(angles, dtype=np.float64)


def _real_scenario(
    name: str,
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64],
    split: int,
    seed: int,
    injection: Injection,
    description: str,
    learn_segments: tuple[int, ...] = (0,),
) -> Scenario:
    test, labels, windows = inject_obstacles(
        ranges[split:], angles, scenario_seed(seed, f"{name}/inject"), injection
    )
    return Scenario(
        name=name,
        seed=seed,
        description=f"{description}; {len(windows)} obstacles added",
        learn=ranges_to_inputs(ranges[:split], DEFAULT_MAX_RANGE),
        test=ranges_to_inputs(test, DEFAULT_MAX_RANGE),
        labels=labels,
        position=np.arange(len(test), dtype=np.float64),
        position_unit="scan",
        segments=(0,),
        label_source="injection: an added obstacle changed an input",
        learn_segments=learn_segments,
    )


def uci_scenario(
    seed: int, *, data: str | os.PathLike[str] | None = None, stride: int = 1
) -> Scenario:
    """UCI wall-following: learn laps 1-3 (three quarters of the log), test lap 4 + obstacles.

    The 24 sensors' bearings are the reader's (:mod:`habsom.io.uci`); the beams are taken
    15 degrees wide (the sensors' spacing). ``stride``: keep every ``stride``-th scan (the
    obstacle windows shrink with it). ``data``: a folder holding
    ``uci-wall-following/sensor_readings_24.data``; by default the copy inside the package
    (:mod:`habsom.datasets`).
    """
    if data is None:  # the copy shipped inside the package: found from any folder
        from habsom.datasets import DATASETS

        path = DATASETS["uci-24"].path
    else:
        path = Path(data) / UCI_FILE
    ranges, angles = _cached_log(path, "uci")
    ranges = ranges[::stride]
    laps = [int(p[0]) for p in np.array_split(np.arange(len(ranges)), 4)]
    split = laps[3]
    return _real_scenario(
        "uci",
        ranges,
        angles,
        int(split),
        seed,
        Injection(events=8, window=(20 // stride, 60 // stride), half_beam=math.radians(7.5)),
        f"UCI wall-following, 24 sonars: learn laps 1-3 ({split} scans), test lap 4 "
        f"({len(ranges) - split} scans)",
        learn_segments=tuple(laps[:3]),
    )


def laser_scenario(seed: int, *, data: str | os.PathLike[str] | None = None) -> Scenario:
    """The real LaserScan bag in 16 sectors: learn the first 60%, test the rest + obstacles."""
    ranges, angles = _cached_log(data_dir(data) / LASER_FILE, "ros")
    split = round(0.6 * len(ranges))
    half = float(np.median(np.abs(np.diff(angles)))) / 2
    return _real_scenario(
        "laser",
        ranges,
        angles,
        split,
        seed,
        Injection(events=3, window=(10, 20), half_beam=half),
        f"LaserScan bag, 16 sectors: learn the first {split} scans, test the last "
        f"{len(ranges) - split}",
    )


#: Scenario key -> builder ``(seed, data, quick) -> Scenario``, in the report's order.
SCENARIOS: dict[str, Callable[[int, str | os.PathLike[str] | None, bool], Scenario]] = {
    "object": lambda s, d, q: sim_scenario("object", "A", "A+object", s, **_short(q)),
    "door": lambda s, d, q: sim_scenario("door", "A", "A*", s, **_short(q)),
    "corridor": lambda s, d, q: sim_scenario("corridor", "A", "B", s, **_short(q)),
    "uci": lambda s, d, q: uci_scenario(s, data=d, stride=4 if q else 1),
    "laser": lambda s, d, q: laser_scenario(s, data=d),
}


def _short(quick: bool) -> dict[str, int]:
    return {"learn_passes": 2, "test_passes": 1} if quick else {}


def build_scenario(
    name: str, seed: int, *, data: str | os.PathLike[str] | None = None, quick: bool = False
) -> Scenario:
    """Build scenario ``name`` (a key of :data:`SCENARIOS`) for ``seed``.

    ``quick``: a smaller version for smoke tests (two learning passes and one test pass in
    the simulator; every fourth UCI scan).

    Raises
    ------
    EvaluationError
        Unknown scenario name.
    ScenarioUnavailableError
        Its data file is missing or cannot be read here (reported as skipped).
    """
    try:
        builder = SCENARIOS[name]
    except KeyError:
        raise EvaluationError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
    return builder(seed, data, quick)
