"""Odometry: where the robot's wheel encoders and gyro say it went, drift included.

A trial's pose (:attr:`~habsom.sim.trial.Trial.distance_m`, ``x_m``, ``y_m``,
``heading_rad``) is where the robot truly was. A robot knows only its odometry: dead
reckoning from its wheels, which drifts. :class:`OdometryDrift` says how; the robot drives
exactly as it would without it (the drift is in what it reports, not in where it goes), and
:func:`dead_reckon` integrates the true path's steps into what the odometry reports:

- the distance of each step is read ``1 + scale`` times too long (a wheel radius off by
  ``scale``), plus, where ``noise`` is given, a random relative error of that standard
  deviation drawn afresh for each step;
- the heading is read ``heading_rad_per_m`` too far counter-clockwise for each metre
  travelled (a gyro bias), plus, where ``heading_noise_rad`` is given, a random walk: an
  error of that standard deviation added at each step;
- the reported position integrates the true displacement of each step, turned by the
  heading error at the middle of the step and stretched by the step's distance error, from
  the true start pose (the odometry's frame is the world's at the start).

So without the random parts the reported distance is exactly the true distance times
``1 + scale``, the reported heading the true heading plus ``heading_rad_per_m`` times the
distance travelled, and with no heading error the reported position is the start plus
``1 + scale`` times the true displacement from it. The random parts come from a generator
of their own, seeded with ``seed`` (distance errors first, then heading errors), so a
trial's own draws (its start and its sonar noise) are the same with and without drift.

>>> import numpy as np
>>> path = np.column_stack([np.arange(6) * 0.02, np.zeros(6), np.zeros(6)])
>>> odo = dead_reckon(path, 0.02, 5, OdometryDrift(scale=0.05))
>>> odo.distance_m.round(3).tolist(), odo.x_m.round(3).tolist()
([0.105], [0.105])
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.core.params import Interval, Param, Table
from habsom.sim._checks import check_table
from habsom.sim.errors import SimulationParameterError

__all__ = ["DRIFT_PARAMS", "Odometry", "OdometryDrift", "dead_reckon"]

#: The numbers of :class:`OdometryDrift` and the values each accepts (finite, in range).
DRIFT_PARAMS: Table = (
    Param(
        "scale",
        "relative error of each step's distance: reported = true x (1 + scale)",
        (Interval(float, -1, 1, "neither"),),
    ),
    Param(
        "heading_rad_per_m",
        "heading error added per metre travelled (rad/m, counter-clockwise positive)",
        (Interval(float, -np.pi, np.pi),),
    ),
    Param(
        "noise",
        "random part: standard deviation of each step's relative distance error",
        (Interval(float, 0, 1, "left"),),
    ),
    Param(
        "heading_noise_rad",
        "random part: standard deviation of each step's heading error (rad), a random walk",
        (Interval(float, 0, np.pi),),
    ),
    Param("seed", "seeds the random parts (a generator of their own)", (Interval(int, 0, None),)),
)


@dataclass(frozen=True)
class OdometryDrift:
    """How the robot's odometry errs (see the module's docstring); all zero: exact odometry.

    Parameters
    ----------
    scale : float, default=0.0
        Reported distance = true distance x ``(1 + scale)``; in ``(-1, 1)`` (``0.05``: 5%
        too far).
    heading_rad_per_m : float, default=0.0
        Heading error growing by this much per metre travelled (rad/m); in ``[-pi, pi]``.
    noise : float, default=0.0
        Standard deviation of each step's random relative distance error; in ``[0, 1)``.
    heading_noise_rad : float, default=0.0
        Standard deviation of each step's random heading error (rad, summed over the steps);
        in ``[0, pi]``.
    seed : int, default=0
        Seeds the random parts.

    Raises
    ------
    SimulationParameterError
        A value outside its range (:data:`DRIFT_PARAMS`), not a number, or not finite.
    """

    scale: float = 0.0
    heading_rad_per_m: float = 0.0
    noise: float = 0.0
    heading_noise_rad: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_table(DRIFT_PARAMS, **asdict(self))


@dataclass(frozen=True)
class Odometry:
    """What the odometry reported at each presented scan (arrays of shape ``(n,)``).

    Attributes
    ----------
    distance_m : ndarray
        Distance travelled since the start, as the odometry measured it (m).
    x_m, y_m, heading_rad : ndarray
        The dead-reckoned pose, in the world's frame at the start.
    """

    distance_m: NDArray[np.float64]
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    heading_rad: NDArray[np.float64]


def dead_reckon(
    path: NDArray[np.float64], step_m: float, every: int, drift: OdometryDrift
) -> Odometry:
    """The odometry of a drive along ``path``, read every ``every`` steps (see the module).

    Parameters
    ----------
    path : ndarray, shape (m + 1, 3)
        Every true pose ``(x, y, heading)``, the start first (:attr:`Trial.path`).
    step_m : float
        True distance of each step (arc length: the robot's speed times its period).
    every : int
        Steps between two presented scans; ``m`` must be a multiple of it. The ``j``-th
        presented scan (from 0) is taken after step ``(j + 1) * every``.
    drift : OdometryDrift

    Raises
    ------
    SimulationParameterError
        A path that is not ``(m + 1, 3)`` with ``m`` a positive multiple of ``every``.
    """
    P = np.asarray(path, dtype=np.float64)
    m = len(P) - 1
    if P.ndim != 2 or P.shape[1] != 3 or every < 1 or m < every or m % every:
        raise SimulationParameterError(
            f"a path of shape {P.shape} does not hold a whole number of {every}-step scans"
        )
    rng = np.random.default_rng(drift.seed)
    eps = rng.standard_normal(m) * drift.noise if drift.noise else np.zeros(m)
    walk = (
        np.cumsum(rng.standard_normal(m) * drift.heading_noise_rad)
        if drift.heading_noise_rad
        else np.zeros(m)
    )
    travelled = step_m * np.arange(1, m + 1)
    err = drift.heading_rad_per_m * travelled + walk  # heading error after each step
    mid = (np.concatenate([[0.0], err[:-1]]) + err) / 2
    stretch = 1.0 + drift.scale + eps
    d = np.diff(P[:, :2], axis=0)
    c, s = np.cos(mid), np.sin(mid)
    dx = stretch * (c * d[:, 0] - s * d[:, 1])
    dy = stretch * (s * d[:, 0] + c * d[:, 1])
    at = np.arange(every - 1, m, every)  # the step each scan is presented after
    return Odometry(
        distance_m=np.cumsum(step_m * stretch)[at],
        x_m=P[0, 0] + np.cumsum(dx)[at],
        y_m=P[0, 1] + np.cumsum(dy)[at],
        heading_rad=P[1:, 2][at] + err[at],
    )
