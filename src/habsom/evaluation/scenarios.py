"""Labelled scenarios: a learning phase, a test phase and a ground-truth label per test scan.

Every scenario is built from one integer seed (same seed, same scans, same labels). Labels
never come from a detector. Each test phase has a *twin*: the same test phase as it would
have been without the change (:attr:`Scenario.twin`), and a test scan is novel where the
change is visible in its inputs:

- simulator scenarios drive each test pass again, along the same path and with the same
  sonar noise, in the learning environment (:func:`habsom.sim.replay_trial`); a scan is
  novel where some sonar's reading differs from its twin's by more than
  :data:`OBSERVABLE_M` (5 cm, five times the sonar noise; see :func:`observable`). The
  *echo labels* (:attr:`Scenario.echo_labels`) say instead where a sonar echoed from a
  feature the learning environment does not have, or would have echoed (in the twin) from
  one the test environment lacks: some of those echoes read what the learned environment
  reads, and no detector can see them;
- real-data scenarios add a post (:func:`inject_obstacles`) to the test phase, or to the
  learning phase only (the ``-gone`` scenarios, :func:`place_posts`); a scan is novel where
  the post changed, or would have changed, one of its inputs.

The scenarios (:data:`SCENARIOS`), first those where something appears:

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

then those where something of the learning phase is gone in the test:

``object-gone``
    learn "A plus an object", test A: the box has been taken away.
``door-closes``
    learn A* (door_2 open), test A: the door has been closed.
``uci-gone``
    as ``uci``, the posts standing in the learning laps (each where the robot passed the
    place of a test-lap post, :func:`match_windows`) and gone from lap 4.
``laser-gone``
    as ``laser``, the posts standing in the learning part and gone from the test part.

and last the same four simulator changes with odometry drift:

``object-drift``, ``door-drift``, ``object-gone-drift``, ``door-closes-drift``
    the passes, scans and labels of ``object``, ``door``, ``object-gone`` and
    ``door-closes`` (the same seeds), the test passes' odometry reading every distance
    :data:`DRIFT_SCALE` (5%) too long (:class:`habsom.sim.OdometryDrift`): only the place
    keys differ, so a detector that does not use them scores them exactly as the plain ones.

Place keys (:meth:`Scenario.places`): where the robot was at each scan as its odometry says,
for detectors that take a place (the place-restricted ceiling, a place memory). The
simulator's are the metres the odometry measured since the first scan of the scan's pass;
the real logs have none: the UCI log holds sonar readings and a class only, and the
LaserScan bag its ``/scan`` topic only (no odometry, pose or transform topic).
"""

from __future__ import annotations

import itertools
import math
import os
import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.evaluation.errors import EvaluationError, ScenarioUnavailableError
from habsom.preprocessing import DEFAULT_MAX_RANGE, ranges_to_inputs

if TYPE_CHECKING:
    from habsom.sim import OdometryDrift, Trial

__all__ = [
    "DRIFT_SCALE",
    "OBJECT_ENVIRONMENT",
    "OBSERVABLE_M",
    "SAME_SCANS",
    "SCENARIOS",
    "Injection",
    "Post",
    "Scenario",
    "build_scenario",
    "data_dir",
    "draw_posts",
    "inject_obstacles",
    "laser_scenario",
    "load_object_environment",
    "match_windows",
    "novel_features",
    "observable",
    "place_posts",
    "scenario_seed",
    "sim_scenario",
    "uci_scenario",
]

#: The "A plus an object" environment file, beside the simulator's shipped environments.
OBJECT_ENVIRONMENT = "A_object.toml"
UCI_FILE = Path("uci-wall-following") / "sensor_readings_24.data"
LASER_FILE = Path("ros-laserscan") / "scan_tools_demo_big.bag"
#: A simulator test scan is novel where some sonar's reading differs from its twin's by more
#: than this (m): five times the sonar noise (``SonarModel.noise_m``, 1 cm a reading).
OBSERVABLE_M = 0.05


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
    echo_labels : ndarray of bool, shape (n_test,), optional
        Simulator: where a sonar echoed from a new feature, or would have echoed from a
        feature that is gone (the labels of the echoes, not of what they read).
    twin : ndarray of float64, shape (n_test, d), optional
        The test phase without the change: what the robot would have read had the test
        environment been the learning one (the plain lap, for a post added to it; the lap
        with the post, for a post gone from it).
    learn_position : ndarray of float64, shape (n_learn,), optional
        Where each learning scan was taken, in :attr:`position_unit` (by default its index).
    learn_places, test_places : ndarray of float64, optional
        Each scan's place key, from what the robot's odometry reports (drift included), not
        from where it truly was: see :meth:`places`. ``None``: the source has no odometry.
    place_source : str
        Where the place keys come from, or why there are none, in words.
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
    echo_labels: NDArray[np.bool_] | None = None
    twin: NDArray[np.float64] | None = None
    learn_position: NDArray[np.float64] | None = None
    learn_places: NDArray[np.float64] | None = None
    test_places: NDArray[np.float64] | None = None
    place_source: str = "none: the source has no odometry"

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
        shapes = (
            (self.echo_labels, (n,)),
            (self.twin, self.test.shape),
            (self.learn_position, (len(self.learn),)),
            (self.learn_places, (len(self.learn),)),
            (self.test_places, (n,)),
        )
        if any(a is not None and a.shape != shape for a, shape in shapes):
            raise EvaluationError(
                f"scenario {self.name!r}: echo labels, twin, learning positions or place keys "
                "do not match the phases' shapes"
            )
        if (self.learn_places is None) != (self.test_places is None):
            raise EvaluationError(
                f"scenario {self.name!r}: place keys for one phase only; give both or neither"
            )

    def places(self, phase: str) -> NDArray[np.float64] | None:
        """Where the robot was, as its odometry says, at each scan of ``phase``.

        Simulator: metres travelled since the first scan of the scan's run (its pass), as
        the odometry measured them, drift included (:attr:`place_source` says which drift).
        ``None`` where the source has no odometry (UCI's log holds the sonar readings and a
        class only; the LaserScan bag holds its scans only).

        Parameters
        ----------
        phase : {"learn", "test"}

        Raises
        ------
        EvaluationError
            Another phase.
        """
        if phase not in ("learn", "test"):
            raise EvaluationError(f"phase {phase!r} must be 'learn' or 'test'")
        return self.learn_places if phase == "learn" else self.test_places

    def steps(self, phase: str = "test") -> NDArray[np.float64]:
        """Route each scan of ``phase`` (``"test"`` or ``"learn"``) stands for: metres where
        positions are metres (the first scan of a run stands for the spacing after it), else
        one scan each."""
        test = phase == "test"
        pos = self.position if test else self.learn_position
        n = len(self.test if test else self.learn)
        if pos is None or not self.metres:
            return np.ones(n)
        step = np.diff(np.concatenate([[0.0], pos]))
        for s in self.segments if test else self.learn_segments:
            step[s] = step[s + 1] if s + 1 < n else step[s]
        return step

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


def observable(ranges: NDArray[np.float64], twin: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Scans where some sonar's reading differs from its twin's by more than :data:`OBSERVABLE_M`.

    The twin shares the scan's path and noise draws, so a difference is the change alone,
    noise-free; the threshold asks that it be larger than what noise does to a reading
    between two passes: the sonar noise is 1 cm a reading (0.45 cm for the presented mean
    of five), so 5 cm is five standard deviations of one reading. Readings are compared
    after the 4 m threshold: a change beyond it is not in the inputs.

    >>> r = np.full((3, 16), 2.0)
    >>> w = r.copy(); w[1, 4] -= 0.03; w[2, 4] -= 0.3
    >>> observable(r, w).tolist()
    [False, False, True]
    """
    return np.asarray(np.abs(ranges - twin).max(axis=1) > OBSERVABLE_M)


def sim_scenario(
    name: str,
    learn_env: str,
    test_env: str,
    seed: int,
    *,
    learn_passes: int = 3,
    test_passes: int = 2,
    length_m: float = 10.0,
    drift: OdometryDrift | None = None,
    stream: str | None = None,
) -> Scenario:
    """Learn ``learn_env`` in ``learn_passes`` passes, test ``test_passes`` passes of ``test_env``.

    Each pass is a :func:`habsom.sim.run_trial` of ``length_m`` with its own seed drawn from
    ``seed`` and ``stream`` (by default ``name``: a scenario of another name with the same
    ``stream`` has the same passes); each test pass is driven again in ``learn_env`` (its
    twin, :func:`habsom.sim.replay_trial`). Labels: :func:`observable` (scan against twin).
    Echo labels: a sonar echoed from one of :func:`novel_features` of ``test_env``, or its
    twin's from one of ``learn_env`` that ``test_env`` lacks. Place keys
    (:meth:`Scenario.places`): each pass's odometry distance since its first scan; ``drift``
    (a :class:`habsom.sim.OdometryDrift`) drifts the test passes' odometry, each pass's
    random part seeded apart (where it has one), and changes nothing else.
    """
    from habsom.sim import replay_trial, run_trial

    key = stream or name
    le, te = _environment(learn_env), _environment(test_env)
    new, gone = novel_features(le, te), novel_features(te, le)
    learn = [
        run_trial(le, seed=scenario_seed(seed, f"{key}/learn", i), length_m=length_m)
        for i in range(learn_passes)
    ]
    tests = [
        run_trial(
            te,
            seed=scenario_seed(seed, f"{key}/test", i),
            length_m=length_m,
            drift=_pass_drift(drift, seed, name, i),
        )
        for i in range(test_passes)
    ]
    twins = [replay_trial(le, t) for t in tests]
    echo = np.array(
        [
            bool(new.intersection(a) or gone.intersection(b))
            for t, w in zip(tests, twins, strict=True)
            for a, b in zip(t.labels, w.labels, strict=True)
        ]
    )
    labels = np.concatenate(
        [observable(t.ranges, w.ranges) for t, w in zip(tests, twins, strict=True)]
    )
    position = np.concatenate([t.distance_m + k * length_m for k, t in enumerate(tests)])
    starts = np.cumsum([0, *(len(t) for t in tests[:-1])])
    changes = [f"{', '.join(sorted(new))} appeared"] if new else []
    changes += [f"{', '.join(sorted(gone))} gone"] if gone else []
    return Scenario(
        name=name,
        seed=seed,
        description=f"learn {learn_env} ({_passes(learn_passes)}), test {test_env} "
        f"({_passes(test_passes)} of {length_m:g} m)"
        + ("" if drift is None else f"; the test passes' odometry drifts ({_drift_text(drift)})"),
        learn=np.ascontiguousarray(np.concatenate([t.inputs for t in learn])),
        test=np.ascontiguousarray(np.concatenate([t.inputs for t in tests])),
        labels=labels,
        position=position,
        position_unit="m",
        segments=tuple(int(s) for s in starts),
        label_source=f"simulator ({'; '.join(changes)}): a sonar's reading differs by more "
        f"than {OBSERVABLE_M * 100:g} cm from the same pass's without the change",
        learn_segments=tuple(range(0, learn_passes * len(learn[0]), len(learn[0]))),
        echo_labels=echo,
        twin=np.ascontiguousarray(np.concatenate([w.inputs for w in twins])),
        learn_position=np.concatenate([t.distance_m + k * length_m for k, t in enumerate(learn)]),
        learn_places=_pass_places(learn),
        test_places=_pass_places(tests),
        place_source="odometry: metres since the first scan of each pass ("
        + ("exact" if drift is None else f"the test passes' drifting: {_drift_text(drift)}")
        + ")",
    )


def _pass_drift(
    drift: OdometryDrift | None, seed: int, name: str, index: int
) -> OdometryDrift | None:
    """Test pass ``index``'s drift: ``drift``, its random part seeded for this pass."""
    if drift is None or not (drift.noise or drift.heading_noise_rad):
        return drift
    return replace(drift, seed=scenario_seed(seed, f"{name}/drift", index))


def _pass_places(trials: list[Trial]) -> NDArray[np.float64]:
    """Each scan's odometry distance since the first scan of its pass."""
    return np.concatenate([t.odometry_distance_m - t.odometry_distance_m[0] for t in trials])


def _drift_text(drift: OdometryDrift) -> str:
    """An odometry drift, in words.

    >>> from habsom.sim import OdometryDrift
    >>> _drift_text(OdometryDrift(scale=0.05)), _drift_text(OdometryDrift())
    ('distance +5%', 'none')
    """
    parts = [f"distance {drift.scale:+.0%}"] if drift.scale else []
    if drift.heading_rad_per_m:
        parts.append(f"heading {math.degrees(drift.heading_rad_per_m):+.1f} deg/m")
    if drift.noise or drift.heading_noise_rad:
        parts.append(
            f"random {drift.noise:.1%} of each step, {math.degrees(drift.heading_noise_rad):.2f} "
            "deg a step"
        )
    return ", ".join(parts) or "none"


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


@dataclass(frozen=True)
class Post:
    """One obstacle of an :class:`Injection`: seen in scans ``[start, stop)``, on the robot's
    left (``side=1``) or right (``-1``), passed ``lateral_m`` away."""

    start: int
    stop: int
    side: float
    lateral_m: float

    def at(self, start: int) -> Post:
        """The same post, passed in the window starting at scan ``start``."""
        return Post(start, start + self.stop - self.start, self.side, self.lateral_m)


def draw_posts(n: int, seed: int, injection: Injection | None = None) -> list[Post]:
    """``injection.events`` posts in ``n`` scans: the windows, then each one's side and distance.

    >>> [(p.stop - p.start) >= 20 for p in draw_posts(400, 0, Injection(events=2))]
    [True, True]
    """
    inj = injection or Injection()
    rng = np.random.default_rng(seed)
    posts = []
    for a, b in _windows(n, inj, rng):
        side = 1.0 if rng.random() < 0.5 else -1.0
        posts.append(Post(a, b, side, float(rng.uniform(*inj.lateral_m))))
    return posts


def place_posts(
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64],
    posts: list[Post],
    injection: Injection | None = None,
    *,
    max_range: float = DEFAULT_MAX_RANGE,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Add ``posts`` to real range scans (see :class:`Injection`); the new ranges and labels.

    A scan is labelled where a post changed one of its inputs
    (``habsom.ranges_to_inputs(ranges, max_range)``).
    """
    inj = injection or Injection()
    R = np.array(ranges, dtype=np.float64, copy=True)
    if R.ndim != 2 or angles.shape != (R.shape[1],):
        raise EvaluationError(f"ranges {R.shape} and angles {angles.shape} do not match")
    for p in posts:
        a, b = p.start, p.stop
        if not 0 <= a < b <= len(R):
            raise EvaluationError(f"post window [{a}, {b}) is outside the {len(R)} scans")
        along = np.linspace(inj.reach_m, -inj.reach_m, b - a)
        dist = np.hypot(along, p.lateral_m)
        bearing = p.side * np.arctan2(p.lateral_m, along)
        spread = np.arcsin(np.minimum(inj.radius_m / dist, 1.0)) + inj.half_beam
        diff = np.angle(np.exp(1j * (angles[None, :] - bearing[:, None])))
        hit = np.abs(diff) <= spread[:, None]
        block = R[a:b]
        seen = (dist - inj.radius_m)[:, None]
        R[a:b] = np.where(hit & (seen <= block - inj.clear_m), seen, block)
    before = ranges_to_inputs(np.asarray(ranges, dtype=np.float64), max_range)
    labels = np.any(ranges_to_inputs(R, max_range) != before, axis=1)
    return R, labels


def inject_obstacles(
    ranges: NDArray[np.float64],
    angles: NDArray[np.float64],
    seed: int,
    injection: Injection | None = None,
    *,
    max_range: float = DEFAULT_MAX_RANGE,
) -> tuple[NDArray[np.float64], NDArray[np.bool_], list[tuple[int, int]]]:
    """Add obstacles to real range scans; return the new ranges, labels and windows.

    :func:`draw_posts` then :func:`place_posts`.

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
    if np.ndim(ranges) != 2:
        raise EvaluationError(f"ranges {np.shape(ranges)} and angles {angles.shape} do not match")
    posts = draw_posts(np.shape(ranges)[0], seed, injection)
    R, labels = place_posts(ranges, angles, posts, injection, max_range=max_range)
    return R, labels, [(p.start, p.stop) for p in posts]


def match_windows(
    learn: NDArray[np.float64],
    test: NDArray[np.float64],
    posts: list[Post],
    segments: tuple[int, ...],
) -> list[Post]:
    """Each test-phase post moved to where the robot passed its place in each learning run.

    The place of a post in a run is the window of the run, as long as the post's, whose
    scans lie nearest the test window's scans (the least sum of squared input distances,
    scan for scan), among windows that no earlier post took. ``learn`` and ``test`` are
    the plain inputs; ``segments`` the first scan of each learning run (a run shorter than
    a window gets no post).

    >>> learn = np.repeat(np.linspace(0, 1, 50)[:, None], 2, axis=1)
    >>> [p.start for p in match_windows(learn, learn[10:30], [Post(5, 10, 1.0, 0.4)], (0,))]
    [15]
    """
    from numpy.lib.stride_tricks import sliding_window_view

    bounds = [*segments, len(learn)]
    taken = np.zeros(len(learn), dtype=bool)
    out = []
    for p in posts:
        window = test[p.start : p.stop]
        n = len(window)
        for lo, hi in itertools.pairwise(bounds):
            if hi - lo < n:
                continue
            runs = sliding_window_view(learn[lo:hi], n, axis=0)  # (offsets, d, n)
            cost = ((runs - window.T[None]) ** 2).sum(axis=(1, 2))
            busy = sliding_window_view(taken[lo:hi], n).any(axis=1)
            if busy.all():
                continue
            start = lo + int(np.argmin(np.where(busy, np.inf, cost)))
            taken[start : start + n] = True
            out.append(p.at(start))
    return sorted(out, key=lambda q: q.start)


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
    *,
    gone: bool = False,
    place_source: str = "none: the source has no odometry",
) -> Scenario:
    """Posts drawn in the test phase (:func:`draw_posts`) and added to it, or (``gone``)
    added, where the robot passed their places, to every learning run only
    (:func:`match_windows`): labelled where they changed, or would have changed, an input."""
    learn, test = ranges[:split], ranges[split:]
    x_learn = ranges_to_inputs(learn, DEFAULT_MAX_RANGE)
    x_test = ranges_to_inputs(test, DEFAULT_MAX_RANGE)
    posts = draw_posts(len(test), scenario_seed(seed, f"{name}/inject"), injection)
    with_posts, labels = place_posts(test, angles, posts, injection)
    x_posts = ranges_to_inputs(with_posts, DEFAULT_MAX_RANGE)
    if gone:
        moved = match_windows(x_learn, x_test, posts, learn_segments)
        x_learn = ranges_to_inputs(place_posts(learn, angles, moved, injection)[0])
        what = (
            f"{len(posts)} obstacles standing in the learning phase ({len(moved)} passes), "
            "gone from the test"
        )
        source = "injection: the obstacle gone would have changed an input"
    else:
        what = f"{len(posts)} obstacles added"
        source = "injection: an added obstacle changed an input"
    return Scenario(
        name=name,
        seed=seed,
        description=f"{description}; {what}",
        learn=x_learn,
        test=x_test if gone else x_posts,
        labels=labels,
        position=np.arange(len(test), dtype=np.float64),
        position_unit="scan",
        segments=(0,),
        label_source=source,
        learn_segments=learn_segments,
        twin=x_posts if gone else x_test,
        place_source=place_source,
    )


def uci_scenario(
    seed: int,
    *,
    data: str | os.PathLike[str] | None = None,
    stride: int = 1,
    gone: bool = False,
) -> Scenario:
    """UCI wall-following: learn laps 1-3 (three quarters of the log), test lap 4 + obstacles.

    The 24 sensors' bearings are the reader's (:mod:`habsom.io.uci`); the beams are taken
    15 degrees wide (the sensors' spacing). ``stride``: keep every ``stride``-th scan (the
    obstacle windows shrink with it). ``data``: a folder holding
    ``uci-wall-following/sensor_readings_24.data``; by default the copy inside the package
    (:mod:`habsom.datasets`). ``gone``: the obstacles stand in laps 1-3 instead, each where
    the robot passed its place, and lap 4 is the plain log (``uci-gone``).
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
        "uci-gone" if gone else "uci",
        ranges,
        angles,
        int(split),
        seed,
        Injection(events=8, window=(20 // stride, 60 // stride), half_beam=math.radians(7.5)),
        f"UCI wall-following, 24 sonars: learn laps 1-3 ({split} scans), test lap 4 "
        f"({len(ranges) - split} scans)",
        learn_segments=tuple(laps[:3]),
        gone=gone,
        place_source="none: the UCI log holds 24 sonar readings and a class per scan, no odometry",
    )


def laser_scenario(
    seed: int, *, data: str | os.PathLike[str] | None = None, gone: bool = False
) -> Scenario:
    """The real LaserScan bag in 16 sectors: learn the first 60%, test the rest + obstacles.

    ``gone``: the obstacles stand in the learning part instead, each where its scans look
    most like the test window's (:func:`match_windows`), and the test part is plain.
    """
    ranges, angles = _cached_log(data_dir(data) / LASER_FILE, "ros")
    split = round(0.6 * len(ranges))
    half = float(np.median(np.abs(np.diff(angles)))) / 2
    return _real_scenario(
        "laser-gone" if gone else "laser",
        ranges,
        angles,
        split,
        seed,
        Injection(events=3, window=(10, 20), half_beam=half),
        f"LaserScan bag, 16 sectors: learn the first {split} scans, test the last "
        f"{len(ranges) - split}",
        gone=gone,
        place_source="none: the bag holds its /scan topic only (no nav_msgs/Odometry, pose "
        "or transform topic)",
    )


#: The drift scenarios' odometry: the test passes' distances read this much too long.
DRIFT_SCALE = 0.05


def _drifting(
    base: str, learn_env: str, test_env: str
) -> Callable[[int, str | os.PathLike[str] | None, bool], Scenario]:
    """The builder of ``base`` with the test passes' odometry :data:`DRIFT_SCALE` long: the
    same passes, scans and labels as ``base`` (its seeds), other place keys."""

    def build(seed: int, data: str | os.PathLike[str] | None, quick: bool) -> Scenario:
        from habsom.sim import OdometryDrift

        return sim_scenario(
            f"{base}-drift",
            learn_env,
            test_env,
            seed,
            drift=OdometryDrift(scale=DRIFT_SCALE),
            stream=base,
            **_short(quick),
        )

    return build


#: The changes with a drift scenario: the base scenario, its learning and test environments.
_DRIFTED = (
    ("object", "A", "A+object"),
    ("door", "A", "A*"),
    ("object-gone", "A+object", "A"),
    ("door-closes", "A*", "A"),
)

#: Scenario key -> builder ``(seed, data, quick) -> Scenario``, in the report's order.
SCENARIOS: dict[str, Callable[[int, str | os.PathLike[str] | None, bool], Scenario]] = {
    "object": lambda s, d, q: sim_scenario("object", "A", "A+object", s, **_short(q)),
    "door": lambda s, d, q: sim_scenario("door", "A", "A*", s, **_short(q)),
    "corridor": lambda s, d, q: sim_scenario("corridor", "A", "B", s, **_short(q)),
    "uci": lambda s, d, q: uci_scenario(s, data=d, stride=4 if q else 1),
    "laser": lambda s, d, q: laser_scenario(s, data=d),
    "object-gone": lambda s, d, q: sim_scenario("object-gone", "A+object", "A", s, **_short(q)),
    "door-closes": lambda s, d, q: sim_scenario("door-closes", "A*", "A", s, **_short(q)),
    "uci-gone": lambda s, d, q: uci_scenario(s, data=d, stride=4 if q else 1, gone=True),
    "laser-gone": lambda s, d, q: laser_scenario(s, data=d, gone=True),
    **{f"{base}-drift": _drifting(base, le, te) for base, le, te in _DRIFTED},
}

#: Scenarios whose passes, scans and labels are another's, only the place keys differing:
#: each drift scenario -> its base. A detector that takes no place keys scores both alike.
SAME_SCANS: dict[str, str] = {f"{base}-drift": base for base, _, _ in _DRIFTED}


def _short(quick: bool) -> dict[str, Any]:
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
