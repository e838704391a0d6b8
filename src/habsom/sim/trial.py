"""A trial: wall-follow (or drive a route) from a jittered start, present a scan every 10 cm.

One step every ``dt`` (2 cm of travel by default): read the sonar ring (one reading of all 16,
with noise), read the infra-red ring, choose a turn rate, move. Every ``spacing_m`` of travel
the robot presents the *smoothed readings*: the mean of the sonar readings taken since the
last presentation (five by default), each first thresholded at ``max_range`` (4 m), as the
paper presents "the smoothed readings from the sonar sensors" every 10 cm. Thresholding first
makes the mean exactly the mean of the filter's inputs, since ``ranges_to_inputs`` is linear
below the threshold. The presented pose is the pose at the moment of presentation.

Randomness: one ``numpy.random.Generator`` seeded with ``seed`` draws the start offsets
(three uniforms) and then, at each step, 16 standard normals for the sonar noise, so the
same seed gives the same trial bit for bit.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from habsom.core.params import Interval, Param, Table
from habsom.models.som import NoveltyFilter
from habsom.preprocessing import DEFAULT_MAX_RANGE, ranges_to_inputs
from habsom.sim import _raycast as K
from habsom.sim._checks import check_table, positive
from habsom.sim.environment import Environment, load_environment
from habsom.sim.errors import SimulationParameterError
from habsom.sim.geometry import compile_geometry
from habsom.sim.odometry import Odometry, OdometryDrift, dead_reckon
from habsom.sim.robot import RobotParams, follow_route, follow_wall, move
from habsom.sim.sensors import InfraredModel, SonarModel

__all__ = [
    "MAX_LENGTH_M",
    "TRIAL_PARAMS",
    "Trial",
    "read_trial_csv",
    "replay_trial",
    "run_trial",
    "write_trial_csv",
]

#: Longest travel of one trial (m): half a million steps of the default 2 cm.
MAX_LENGTH_M = 10_000.0
_DISTANCE = (Interval(float, 0, MAX_LENGTH_M, "right"),)
#: The numbers :func:`run_trial` takes and the values each accepts (finite, in range);
#: ``seed`` and ``noise_m`` may also be ``None`` (not given).
TRIAL_PARAMS: Table = (
    Param("seed", "seeds the start offset and the sonar noise", (Interval(int, 0, None),)),
    Param("length_m", "distance to travel (m)", _DISTANCE),
    Param("spacing_m", "present one scan per this many metres of travel", _DISTANCE),
    Param("noise_m", "sonar noise standard deviation (m)", (Interval(float, 0, None),)),
)
_OPTIONAL = ("seed", "noise_m")


@dataclass
class Trial:
    """What a trial presented, one row per presented scan.

    Attributes
    ----------
    env_name : str
    seed : int or None
    distance_m : ndarray, shape (n,)
        Distance travelled at each presentation (m).
    x_m, y_m, heading_rad : ndarray, shape (n,)
        Pose at each presentation.
    ranges : ndarray, shape (n, 16)
        Smoothed sonar readings (m), thresholded at ``max_range_m``, before normalising.
    inputs : ndarray, shape (n, 16)
        ``habsom.ranges_to_inputs(ranges, max_range_m)``: what the filter sees.
    labels : list of tuple of str
        Features that echoed to any sonar since the last presentation; ``()``: plain wall.
    novelty : ndarray, shape (n,) or None
        The filter's novelty of each scan, when a filter was given.
    path : ndarray, shape (n_steps + 1, 3)
        Every pose of the trial ``(x, y, heading)``, start included.
    min_clearance_m : float
        Smallest distance between the robot's body and any wall during the trial.
    max_range_m : float
        The threshold applied to the readings.
    odometry : Odometry, optional
        What the robot's odometry reported at each presentation, for a trial run with an
        :class:`~habsom.sim.odometry.OdometryDrift`; ``None``: the odometry is exact (it
        reports the true pose above).
    """

    env_name: str
    seed: int | None
    distance_m: NDArray[np.float64]
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]
    ranges: NDArray[np.float64]
    inputs: NDArray[np.float64]
    labels: list[tuple[str, ...]]
    novelty: NDArray[np.float64] | None
    path: NDArray[np.float64]
    min_clearance_m: float = math.inf
    max_range_m: float = DEFAULT_MAX_RANGE
    odometry: Odometry | None = None

    @property
    def odometry_distance_m(self) -> NDArray[np.float64]:
        """Distance travelled at each presentation as the odometry reports it: the drifted
        odometry's where the trial has one, else the true :attr:`distance_m`."""
        return self.distance_m if self.odometry is None else self.odometry.distance_m

    @property
    def collided(self) -> bool:
        """Whether the body touched a wall or an object."""
        return self.min_clearance_m <= 0.0

    def __len__(self) -> int:
        return len(self.distance_m)


def run_trial(
    env: Environment | str | os.PathLike[str],
    seed: int | None = 0,
    *,
    length_m: float = 10.0,
    spacing_m: float = 0.1,
    noise_m: float | None = None,
    filt: NoveltyFilter | None = None,
    learn: bool = True,
    forget: bool = True,
    max_range: float = DEFAULT_MAX_RANGE,
    sonar: SonarModel | None = None,
    infrared: InfraredModel | None = None,
    robot: RobotParams | None = None,
    drift: OdometryDrift | None = None,
) -> Trial:
    """Run one trial in ``env`` and return what it presented.

    Parameters
    ----------
    env : Environment, str or path
        An environment, a shipped name (``"A"``, ``"B"``, ``"A*"``, ``"control"``) or a TOML file.
    seed : int or None, default=0
        Seeds the start offset and the sonar noise.
    length_m : float, default=10.0
        Stop after this distance of travel (the paper: 10 m).
    spacing_m : float, default=0.1
        Present a scan every ``spacing_m`` of travel (the paper: 10 cm); a multiple of the
        step length ``speed_m_s * dt_s`` (2 cm by default), rounded to the nearest one.
    noise_m : float, optional
        Standard deviation of the sonar noise (m); default ``sonar.noise_m`` (0.01).
    filt : NoveltyFilter, optional
        Fed each presented scan in turn, ``filt.step(inputs, learn=learn, forget=forget)``.
    learn, forget : bool, default=True
        Passed to the filter.
    max_range : float, default=4.0
        The paper's threshold (m).
    sonar, infrared, robot : optional
        Sensor and robot models (defaults: :class:`SonarModel`, :class:`InfraredModel`,
        :class:`RobotParams`).
    drift : OdometryDrift, optional
        Odometry drift: :attr:`Trial.odometry` is then what the drifting odometry reported
        (:func:`~habsom.sim.odometry.dead_reckon`). The robot drives, senses and presents
        exactly as without it.

    Returns
    -------
    Trial

    Raises
    ------
    SimulationParameterError
        A number outside its range (:data:`TRIAL_PARAMS`), a spacing shorter than one step
        or longer than the trial.

    Examples
    --------
    >>> t = run_trial("A", seed=1)
    >>> len(t), t.ranges.shape, sorted({f for lab in t.labels for f in lab})[:2]
    (100, (100, 16), ['crack', 'door_1'])
    """
    given = {"seed": seed, "length_m": length_m, "spacing_m": spacing_m, "noise_m": noise_m}
    check_table(TRIAL_PARAMS, _OPTIONAL, **given)
    if not isinstance(env, Environment):
        env = load_environment(env)
    robot = robot or RobotParams()
    per, n_present = _steps(length_m, spacing_m, robot)
    max_range = positive("max_range", max_range)
    sonar = sonar or SonarModel()
    if noise_m is not None:
        sonar = replace(sonar, noise_m=noise_m)
    infrared = infrared or InfraredModel()
    if filt is not None and filt.dim != sonar.n_sonars:
        raise SimulationParameterError(
            f"the filter takes {filt.dim} inputs, the ring has {sonar.n_sonars} sonars"
        )
    beh = env.behaviour
    if beh.mode == "wall_follow" and beh.distance_m <= robot.radius_m:
        raise SimulationParameterError(
            f"{env.name}: follow distance {beh.distance_m} m is inside the body "
            f"(radius {robot.radius_m} m)"
        )
    rng = np.random.default_rng(seed)
    run = _Drive(env, sonar, infrared, robot, max_range)
    run.start(rng)
    out = run.present(rng, per, n_present)
    novelty = None
    if filt is not None:
        inputs = ranges_to_inputs(out[0], max_range)
        novelty = np.array([filt.step(v, learn=learn, forget=forget) for v in inputs])
    trial = _collect(env.name, seed, run, out, novelty)
    if drift is not None:
        trial.odometry = dead_reckon(trial.path, robot.speed_m_s * robot.dt_s, per, drift)
    return trial


def _collect(
    name: str,
    seed: int | None,
    run: _Drive,
    out: tuple[NDArray[np.float64], NDArray[np.float64], list[tuple[str, ...]]],
    novelty: NDArray[np.float64] | None,
) -> Trial:
    """The :class:`Trial` of a drive: what :meth:`_Drive.present` returned, and its path."""
    out_r, out_pose, labels = out
    return Trial(
        env_name=name,
        seed=seed,
        distance_m=out_pose[:, 0].copy(),
        x_m=out_pose[:, 1].copy(),
        y_m=out_pose[:, 2].copy(),
        heading_rad=out_pose[:, 3].copy(),
        ranges=out_r,
        inputs=ranges_to_inputs(out_r, run.max_range),
        labels=labels,
        novelty=novelty,
        path=np.array(run.path),
        min_clearance_m=float(run.min_clear),
        max_range_m=run.max_range,
    )


def replay_trial(
    env: Environment | str | os.PathLike[str],
    trial: Trial,
    *,
    sonar: SonarModel | None = None,
    infrared: InfraredModel | None = None,
    robot: RobotParams | None = None,
) -> Trial:
    """Drive ``trial``'s path again in ``env``, with the same sonar noise: its twin.

    The robot takes every pose of ``trial.path`` in turn (it does not steer: the path is
    the trial's, even where ``env``'s walls would have turned it), and the generator seeded
    with ``trial.seed`` draws what :func:`run_trial` drew (the start offsets, unused here,
    then the sonar noise of every step). So a scan of the twin differs from the trial's only
    where ``env``'s geometry differs from the trial's environment along the path: the twin
    of a trial in "A plus a box" driven in A is the same pass without the box. The models
    (``sonar``, ``infrared``, ``robot``) must be the trial's.

    Raises
    ------
    SimulationParameterError
        A trial without a seed (read from a CSV), or whose path does not hold a whole number
        of steps per presented scan.

    Examples
    --------
    >>> t = run_trial("A", seed=1)
    >>> bool((replay_trial("A", t).ranges == t.ranges).all())
    True
    """
    if trial.seed is None:
        raise SimulationParameterError("a trial without a seed (read from a file) has no twin")
    n, steps = len(trial), len(trial.path) - 1
    if n < 1 or steps % n:
        raise SimulationParameterError(
            f"the trial's path of {steps} steps is not a whole number of steps for each of "
            f"its {n} scans"
        )
    if not isinstance(env, Environment):
        env = load_environment(env)
    run = _Replay(
        env,
        sonar or SonarModel(),
        infrared or InfraredModel(),
        robot or RobotParams(),
        trial.max_range_m,
    )
    run.poses = np.asarray(trial.path, dtype=np.float64)
    rng = np.random.default_rng(trial.seed)
    run.start(rng)
    return _collect(env.name, trial.seed, run, run.present(rng, steps // n, n), None)


def _steps(length_m: float, spacing_m: float, robot: RobotParams) -> tuple[int, int]:
    """Steps between presentations, and presentations in ``length_m`` of travel."""
    length = positive("length_m", length_m)
    spacing = positive("spacing_m", spacing_m)
    step = robot.speed_m_s * robot.dt_s
    per = round(spacing / step)
    if per < 1:
        raise SimulationParameterError(
            f"spacing_m={spacing_m!r} is shorter than one step of {step} m"
        )
    n = round(length / (per * step))
    if n < 1:
        raise SimulationParameterError(
            f"spacing_m={spacing_m!r} is longer than length_m={length_m!r}: the trial would"
            " present no scan"
        )
    return per, n


class _Drive:
    """The robot in its environment: its pose, its sensors' buffers, the path so far."""

    def __init__(
        self,
        env: Environment,
        sonar: SonarModel,
        infrared: InfraredModel,
        robot: RobotParams,
        max_range: float,
    ) -> None:
        self.env, self.sonar, self.infrared, self.robot = env, sonar, infrared, robot
        self.max_range = max_range
        self.geo = compile_geometry(env, sonar)
        self.route = np.asarray(env.behaviour.route, dtype=np.float64).reshape(-1, 2)
        self.echo = np.empty(sonar.n_sonars)
        self.feat = np.empty(sonar.n_sonars, dtype=np.int64)
        self.ir = np.empty(infrared.n_sensors)
        self.x = self.y = self.h = 0.0
        self.path: list[tuple[float, float, float]] = []
        self.min_clear = math.inf
        self.progress = 0.0

    def start(self, rng: np.random.Generator) -> None:
        """Place the robot at the environment's start, jittered by three uniforms."""
        st = self.env.start
        u_along, u_across, u_head = rng.uniform(-1.0, 1.0, 3)
        x = st.x_m + st.jitter_along_m * u_along * math.cos(st.heading_rad)
        x -= st.jitter_across_m * u_across * math.sin(st.heading_rad)
        y = st.y_m + st.jitter_along_m * u_along * math.sin(st.heading_rad)
        y += st.jitter_across_m * u_across * math.cos(st.heading_rad)
        self.x, self.y, self.h = x, y, st.heading_rad + st.jitter_heading_rad * u_head
        self.path = [(self.x, self.y, self.h)]
        self.min_clear = K.clearance(self.x, self.y, self.geo.seg) - self.robot.radius_m

    def sense(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """One reading of the sonar ring (thresholded) and of the infra-red ring; the sonar
        features that echoed are left in ``self.feat``."""
        s, geo = self.sonar, self.geo
        K.sonar_ring(
            self.x,
            self.y,
            self.h,
            geo.seg,
            geo.pts,
            s.angles,
            s.ray_offsets,
            s.mount_radius_m,
            s.half_cone,
            s.height_m,
            self.echo,
            self.feat,
        )
        reading = np.minimum(s.readings(self.echo, rng.standard_normal(s.n_sonars)), self.max_range)
        i = self.infrared
        K.ray_ring(
            self.x,
            self.y,
            self.h,
            geo.seg,
            i.angles,
            i.mount_radius_m,
            i.height_m,
            i.range_m,
            self.ir,
        )
        return reading

    def move(self) -> None:
        """Choose a turn rate (wall following or the route) and take one step."""
        beh, robot, i = self.env.behaviour, self.robot, self.infrared
        if beh.mode == "route":
            w, self.progress = follow_route(
                self.x, self.y, self.h, self.route, self.progress, robot
            )
        else:
            w = follow_wall(self.ir, i.angles, i.mount_radius_m, beh.side, beh.distance_m, robot)
        self.x, self.y, self.h = move(self.x, self.y, self.h, robot.speed_m_s, w, robot.dt_s)
        self.path.append((self.x, self.y, self.h))
        self.min_clear = min(
            self.min_clear, K.clearance(self.x, self.y, self.geo.seg) - robot.radius_m
        )

    def present(
        self, rng: np.random.Generator, per: int, n_present: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], list[tuple[str, ...]]]:
        """Drive ``n_present * per`` steps; every ``per`` steps present the mean reading, the
        pose ``(distance, x, y, heading)`` and the features that echoed since the last one."""
        ns = self.sonar.n_sonars
        step = self.robot.speed_m_s * self.robot.dt_s
        acc = np.zeros(ns)
        seen: set[int] = set()
        out_r = np.empty((n_present, ns))
        out_pose = np.empty((n_present, 4))
        labels: list[tuple[str, ...]] = []
        for k in range(n_present * per):
            acc += self.sense(rng)
            seen.update(int(f) for f in self.feat if f >= 0)
            self.move()
            if (k + 1) % per == 0:
                j = (k + 1) // per - 1
                out_r[j] = acc / per
                out_pose[j] = round((k + 1) * step, 9), self.x, self.y, self.h
                labels.append(tuple(self.geo.feature_names[f] for f in sorted(seen)))
                acc[:] = 0.0
                seen.clear()
        return out_r, out_pose, labels


class _Replay(_Drive):
    """A drive along given poses (:attr:`poses`, set before :meth:`start`): the same
    sensing, no steering."""

    poses: NDArray[np.float64]
    k: int = 0

    def start(self, rng: np.random.Generator) -> None:
        """Draw the start offsets (as :meth:`_Drive.start` does) and stand at the first pose."""
        rng.uniform(-1.0, 1.0, 3)
        self.k = 0
        self.x, self.y, self.h = (float(v) for v in self.poses[0])
        self.path = [(self.x, self.y, self.h)]
        self.min_clear = K.clearance(self.x, self.y, self.geo.seg) - self.robot.radius_m

    def move(self) -> None:
        """Take the next pose."""
        self.k += 1
        self.x, self.y, self.h = (float(v) for v in self.poses[self.k])
        self.path.append((self.x, self.y, self.h))
        self.min_clear = min(
            self.min_clear, K.clearance(self.x, self.y, self.geo.seg) - self.robot.radius_m
        )


def trial_columns(trial: Trial) -> dict[str, list[str] | NDArray[np.float64]]:
    """The CSV columns of a trial: pose, ``sonar_0 .. sonar_15`` (m), ``features`` and
    ``environment`` (the environment's name on every row, so that a drawing can check it)."""
    cols: dict[str, list[str] | NDArray[np.float64]] = {
        "distance_m": trial.distance_m,
        "x_m": trial.x_m,
        "y_m": trial.y_m,
        "heading_rad": trial.heading_rad,
    }
    for i in range(trial.ranges.shape[1]):
        cols[f"sonar_{i}"] = trial.ranges[:, i]
    if trial.novelty is not None:
        cols["novelty"] = trial.novelty
    cols["features"] = [";".join(lab) for lab in trial.labels]
    cols["environment"] = [trial.env_name] * len(trial.labels)
    return cols


def write_trial_csv(trial: Trial, path: str | os.PathLike[str]) -> None:
    """Write a trial as CSV, one row per presented scan (see :func:`trial_columns`)."""
    from habsom.io.csv import write_csv

    write_csv(path, trial_columns(trial))


def read_trial_csv(path: str | os.PathLike[str], max_range: float = DEFAULT_MAX_RANGE) -> Trial:
    """Read a trial CSV written by :func:`write_trial_csv` (the path is the presented poses).

    The trial's ``env_name`` is the ``environment`` column's; a file without one (written
    before the column existed) gets ``""``: the environment is unknown.
    """
    from habsom.io.csv import read_csv

    t = read_csv(path)
    sonar_cols = sorted(
        (c for c in t.names if c.startswith("sonar_")), key=lambda c: int(c.split("_")[1])
    )
    if not sonar_cols:
        raise SimulationParameterError(f"{path}: no sonar_* columns")
    ranges = np.column_stack([t.column(c) for c in sonar_cols])
    feats = t.labels.get("features", [""] * len(ranges))
    x, y, hd = t.column("x_m"), t.column("y_m"), t.column("heading_rad")
    return Trial(
        env_name=_one_environment(path, t.labels.get("environment")),
        seed=None,
        distance_m=t.column("distance_m"),
        x_m=x,
        y_m=y,
        heading_rad=hd,
        ranges=ranges,
        inputs=ranges_to_inputs(ranges, max_range),
        labels=[tuple(f.split(";")) if f else () for f in feats],
        novelty=t.column("novelty") if "novelty" in t.names else None,
        path=np.column_stack([x, y, hd]),
        max_range_m=max_range,
    )


def _one_environment(path: str | os.PathLike[str], names: list[str] | None) -> str:
    if not names:
        return ""
    found = sorted(set(names))
    if len(found) > 1:
        raise SimulationParameterError(
            f"{path}: rows from several environments ({', '.join(found)}); one trial a file"
        )
    return found[0]
