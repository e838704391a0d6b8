"""CARMEN log files (``.log``, ``.clf``, plain or gzipped), as in the Radish collection.

One message per line, fields separated by spaces, ``#`` starting a comment. The lines read:

- ``ODOM x y theta tv rv accel ipc_timestamp ipc_hostname logger_timestamp``
- ``FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_timestamp ipc_hostname
  logger_timestamp`` (the front laser; ``RLASER``, the rear one, has the same fields). The
  old format does not record the beams' geometry; as CARMEN itself does, the first beam is
  at -90 degrees and the step is guessed from ``n`` (181 or 180 beams: 1 degree; 361 or 360:
  0.5; 401 or 400: 0.25; else 180 degrees over ``n - 1`` steps); ``x y theta`` is the
  laser's pose, ``odom_*`` the robot's odometry.
- ``ROBOTLASER1 laser_type start_angle fov angular_resolution maximum_range accuracy
  remission_mode n r_1 .. r_n m e_1 .. e_m laser_x laser_y laser_theta robot_x robot_y
  robot_theta tv rv forward_safety_dist side_safety_dist turn_axis ipc_timestamp
  ipc_hostname logger_timestamp``.

Other messages (``PARAM``, ``SYNC``, ``TRUEPOS``, ``RAWLASER*``, ...) are skipped. Angles are
radians, distances metres, times seconds. A reading of 0 or less, or at or beyond the laser's
maximum range (80 m where the line does not say), is no echo. A time that is not a number
(``nan``, ``inf``) takes the time of the line of the same message before it, and is counted
(:mod:`habsom.io.times` warns about it); any other field must be a finite number.

:func:`read_carmen` gives every laser message and the odometry as arrays, beams and all;
:data:`READER` (format ``"carmen"`` of :func:`habsom.io.read_log`) reduces one laser's scans
to sectors as for a ``LaserScan`` and takes the robot's odometry pose of each laser line.
"""

from __future__ import annotations

import gzip
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from habsom.errors import InputError
from habsom.io.formats import ReadOptions
from habsom.io.log import ScanLog
from habsom.io.rings import sector_angles, sectors
from habsom.io.sniff import SNIFF_CHARS
from habsom.io.times import fill_missing_ns

__all__ = [
    "LASER_MESSAGES",
    "READER",
    "CarmenLaser",
    "CarmenLog",
    "CarmenOdometry",
    "iter_carmen",
    "read_carmen",
]

#: The laser messages read, in the order the default laser is chosen.
LaserMessage = Literal["FLASER", "ROBOTLASER1", "RLASER"]
LASER_MESSAGES: tuple[LaserMessage, ...] = get_args(LaserMessage)
#: The maximum range CARMEN assumes where a line does not state it (m).
DEFAULT_MAX_RANGE_M = 80.0
_KNOWN = frozenset(
    {*LASER_MESSAGES, "ODOM", "PARAM", "SYNC", "TRUEPOS", "RAWLASER1", "RAWLASER2",
     "RAWLASER3", "RAWLASER4", "ROBOTLASER2", "NMEAGGA", "NMEARMC", "SONAR", "BUMPER"}
)  # fmt: skip
_SUFFIXES = (".log", ".clf", ".log.gz", ".clf.gz", ".gz")


@dataclass(frozen=True)
class LaserLine:
    """One laser line: the beams, their geometry, the poses and the time."""

    message: LaserMessage
    ranges: NDArray[np.float64]
    start_angle: float
    angular_resolution: float
    max_range: float
    laser_pose: tuple[float, float, float]
    robot_pose: tuple[float, float, float]
    stamp_ns: int | None  # None: the time is not a number (nan, inf)
    line: int


@dataclass(frozen=True)
class OdometryLine:
    """One ``ODOM`` line."""

    pose: tuple[float, float, float]
    tv: float
    rv: float
    stamp_ns: int | None
    line: int


@dataclass(frozen=True)
class CarmenLaser:
    """Every scan of one laser message, in file order.

    Attributes
    ----------
    message : {"FLASER", "RLASER", "ROBOTLASER1"}
    ranges : ndarray of float64, shape (n_scans, n_beams)
        As written in the log (m).
    angles : ndarray of float64, shape (n_beams,)
        Bearing of each beam in the laser's frame (rad, counter-clockwise from its front).
    max_range : float
        Readings at or beyond it are no echo (m).
    laser_pose, robot_pose : ndarray of float64, shape (n_scans, 3)
        ``x`` (m), ``y`` (m), ``theta`` (rad) of the laser and of the robot's odometry.
    stamp_ns : ndarray of int64, shape (n_scans,)
        The ``ipc_timestamp`` of each line (ns, read exactly from its decimal digits); one
        that is not a number (``nan``, ``inf``) takes the time of the line before it.
    non_finite_times : int
        How many ``ipc_timestamp`` fields were not a number.
    """

    message: LaserMessage
    ranges: NDArray[np.float64]
    angles: NDArray[np.float64]
    max_range: float
    laser_pose: NDArray[np.float64]
    robot_pose: NDArray[np.float64]
    stamp_ns: NDArray[np.int64]
    non_finite_times: int = 0


@dataclass(frozen=True)
class CarmenOdometry:
    """The ``ODOM`` lines: pose ``(x, y, theta)`` (m, m, rad), velocities, time (ns)."""

    pose: NDArray[np.float64]
    tv: NDArray[np.float64]
    rv: NDArray[np.float64]
    stamp_ns: NDArray[np.int64]


@dataclass(frozen=True)
class CarmenLog:
    """A whole CARMEN log: each laser message that occurs, and the odometry if any."""

    lasers: dict[LaserMessage, CarmenLaser]
    odometry: CarmenOdometry | None


def guess_angular_resolution(n: int) -> float:
    """CARMEN's guess of the beam step of an old-format laser line of ``n`` beams (rad)."""
    if n in (180, 181):
        return np.pi / 180
    if n in (360, 361):
        return np.pi / 360
    if n in (400, 401):
        return np.pi / 720
    return np.pi / max(n - 1, 1)


def _open_text(path: Path) -> IO[str]:
    with path.open("rb") as fh:
        gz = fh.read(2) == b"\x1f\x8b"
    if gz:
        return gzip.open(path, "rt", encoding="ascii", errors="strict")
    return path.open(encoding="ascii", errors="strict")


def parse_stamp_ns(field: str) -> int:
    """A decimal time in seconds (``"976052857.162406"``) as integer nanoseconds, exactly."""
    sign = -1 if field.startswith("-") else 1
    whole, _, frac = field.lstrip("+-").partition(".")
    if not (whole or frac) or not (whole or "0").isdigit() or (frac and not frac.isdigit()):
        float(field)  # exponent forms: fall back on a float, else raise ValueError
        return round(float(field) * 1e9)
    return sign * (int(whole or "0") * 10**9 + int((frac + "000000000")[:9]))


class _Fields:
    """The fields of one line, consumed left to right, with errors naming file and line."""

    def __init__(self, path: Path, line: int, tokens: list[str]) -> None:
        self.path, self.line, self.tokens, self.pos = path, line, tokens, 1

    def _take(self, what: str) -> str:
        if self.pos >= len(self.tokens):
            raise InputError(
                f"{self.path}:{self.line}: {self.tokens[0]} line ends before its {what}"
            )
        self.pos += 1
        return self.tokens[self.pos - 1]

    def number(self, what: str) -> float:
        tok = self._take(what)
        try:
            v = float(tok)
        except ValueError:
            raise InputError(
                f"{self.path}:{self.line}: {self.tokens[0]} {what} is {tok!r}, not a number"
            ) from None
        if not np.isfinite(v):
            raise InputError(f"{self.path}:{self.line}: {self.tokens[0]} {what} is {tok}")
        return v

    def count(self, what: str) -> int:
        v = self.number(what)
        if v != int(v) or v < 0 or v > 100_000:
            raise InputError(
                f"{self.path}:{self.line}: {self.tokens[0]} {what} is {v:g}, not a count"
            )
        return int(v)

    def numbers(self, n: int, what: str) -> NDArray[np.float64]:
        if self.pos + n > len(self.tokens):
            raise InputError(
                f"{self.path}:{self.line}: {self.tokens[0]} announces {n} {what}, "
                f"the line has {len(self.tokens) - self.pos} fields left"
            )
        return np.array([self.number(what) for _ in range(n)])

    def pose(self, what: str) -> tuple[float, float, float]:
        return (self.number(f"{what} x"), self.number(f"{what} y"), self.number(f"{what} theta"))

    def stamp(self) -> int | None:
        """The ``ipc_timestamp`` (ns), or ``None`` where it is ``nan`` or infinite."""
        tok = self._take("ipc_timestamp")
        try:
            if not np.isfinite(float(tok)):
                return None
            return parse_stamp_ns(tok)
        except ValueError:
            raise InputError(
                f"{self.path}:{self.line}: {self.tokens[0]} ipc_timestamp is {tok!r}, not a time"
            ) from None


def _laser(f: _Fields) -> LaserLine:
    message: LaserMessage = f.tokens[0]  # type: ignore[assignment]
    if message == "ROBOTLASER1":
        f.number("laser_type")
        start = f.number("start_angle")
        f.number("field_of_view")
        step = f.number("angular_resolution")
        max_range = f.number("maximum_range")
        f.number("accuracy")
        f.number("remission_mode")
        ranges = f.numbers(f.count("num_readings"), "range readings")
        f.numbers(f.count("num_remissions"), "remission values")
        laser_pose, robot_pose = f.pose("laser"), f.pose("robot")
        for what in ("tv", "rv", "forward_safety_dist", "side_safety_dist", "turn_axis"):
            f.number(what)
    else:
        ranges = f.numbers(f.count("num_readings"), "range readings")
        start, step = -np.pi / 2, guess_angular_resolution(len(ranges))
        max_range = DEFAULT_MAX_RANGE_M
        laser_pose, robot_pose = f.pose("laser"), f.pose("odom")
    return LaserLine(
        message, ranges, start, step, max_range, laser_pose, robot_pose, f.stamp(), f.line
    )


def iter_carmen(path: str | os.PathLike[str]) -> Iterator[LaserLine | OdometryLine]:
    """The laser and odometry lines of a CARMEN log, one at a time, in file order.

    Raises
    ------
    InputError
        A laser or odometry line that is short, has a non-number where a number belongs, or
        a file that is not ASCII text; the message names the file and the line.
    """
    p = Path(path)
    try:
        with _open_text(p) as fh:
            for number, text in enumerate(fh, start=1):
                tokens = text.split()
                if not tokens or tokens[0].startswith("#"):
                    continue
                f = _Fields(p, number, tokens)
                if tokens[0] in LASER_MESSAGES:
                    yield _laser(f)
                elif tokens[0] == "ODOM":
                    pose = f.pose("odometry")
                    tv, rv = f.number("tv"), f.number("rv")
                    f.number("accel")
                    yield OdometryLine(pose, tv, rv, f.stamp(), number)
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not a CARMEN text log (byte {exc.start}: not ASCII)") from None
    except (EOFError, gzip.BadGzipFile) as exc:
        raise InputError(f"{p}: damaged gzip file ({exc or 'truncated'})") from None


def read_carmen(path: str | os.PathLike[str]) -> CarmenLog:
    """Every laser message's scans and the odometry of a CARMEN log, as arrays.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tiny.log"
    >>> _ = p.write_text(
    ...     "ODOM 0 0 0 0 0 0 1.5 host 0.1\\n"
    ...     "FLASER 3 1.0 2.0 81.9 0.1 0 0 0 0 0 1.75 host 0.2\\n"
    ... )
    >>> log = read_carmen(p)
    >>> log.lasers["FLASER"].ranges.tolist(), log.lasers["FLASER"].stamp_ns.tolist()
    ([[1.0, 2.0, 81.9]], [1750000000])
    >>> log.odometry.pose.tolist() if log.odometry else None
    [[0.0, 0.0, 0.0]]
    """
    p = Path(path)
    lasers: dict[LaserMessage, list[LaserLine]] = {}
    odom: list[OdometryLine] = []
    for rec in iter_carmen(p):
        if isinstance(rec, OdometryLine):
            odom.append(rec)
            continue
        same = lasers.setdefault(rec.message, [])
        if same and (
            len(rec.ranges) != len(same[0].ranges)
            or (rec.start_angle, rec.angular_resolution)
            != (same[0].start_angle, same[0].angular_resolution)
        ):
            raise InputError(
                f"{p}:{rec.line}: {rec.message} has {len(rec.ranges)} beams from "
                f"{rec.start_angle:g} rad, line {same[0].line} had {len(same[0].ranges)} from "
                f"{same[0].start_angle:g}: one laser's geometry must not change"
            )
        same.append(rec)
    return CarmenLog(
        {name: _stack(recs) for name, recs in lasers.items()},
        CarmenOdometry(
            np.array([o.pose for o in odom]),
            np.array([o.tv for o in odom]),
            np.array([o.rv for o in odom]),
            fill_missing_ns([o.stamp_ns for o in odom])[0],
        )
        if odom
        else None,
    )


def _stack(recs: list[LaserLine]) -> CarmenLaser:
    first = recs[0]
    n = len(first.ranges)
    stamps, missing = fill_missing_ns([r.stamp_ns for r in recs])
    return CarmenLaser(
        first.message,
        np.array([r.ranges for r in recs]).reshape(len(recs), n),
        first.start_angle + first.angular_resolution * np.arange(n, dtype=np.float64),
        min(r.max_range for r in recs),
        np.array([r.laser_pose for r in recs]),
        np.array([r.robot_pose for r in recs]),
        stamps,
        missing,
    )


class _CarmenReader:
    name = "carmen"

    def sniff(self, path: Path) -> bool:
        if not path.is_file() or not path.name.lower().endswith(_SUFFIXES):
            return False
        try:
            with _open_text(path) as fh:
                for _ in range(200):  # lines of at most SNIFF_CHARS: bounded however it is
                    text = fh.readline(SNIFF_CHARS)
                    if not text:
                        break
                    tokens = text.split()
                    if tokens and not tokens[0].startswith("#"):
                        return tokens[0] in _KNOWN
        except (OSError, UnicodeDecodeError, EOFError):
            return False
        return False

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        log = read_carmen(path)
        if not log.lasers:
            raise InputError(
                f"{path}: no laser lines ({', '.join(LASER_MESSAGES)}) in this CARMEN log"
            )
        if options.topics:
            if len(options.topics) > 1 or options.topics[0] not in log.lasers:
                raise InputError(
                    f"{path}: choose one laser with `topics`; the log has "
                    + ", ".join(f"{k} ({len(v.stamp_ns)} scans)" for k, v in log.lasers.items())
                )
            name = next(m for m in LASER_MESSAGES if m == options.topics[0])
        else:
            name = next(m for m in LASER_MESSAGES if m in log.lasers)
        laser = log.lasers[name]
        others = [k for k in log.lasers if k != name]
        notes = [
            f"{path.name}: laser {name} ({len(laser.stamp_ns)} scans of {laser.ranges.shape[1]} "
            "beams), poses from its lines' odometry"
            + (f"; also {', '.join(others)} (choose with --topic)" if others else "")
        ]
        top = float(np.nextafter(laser.max_range, 0.0))  # at the maximum: no echo
        values = sectors(laser.ranges, options.sectors, range_min=0.0, range_max=top)
        angles = sector_angles(
            len(laser.angles),
            options.sectors,
            angle_min=float(laser.angles[0]),
            angle_increment=float(laser.angles[1] - laser.angles[0])
            if len(laser.angles) > 1
            else 0.0,
        )
        if name == "RLASER":
            angles = np.mod(angles + np.pi, 2 * np.pi)
        return ScanLog(
            values,
            options.kind or "ranges",
            angles=angles,
            stamp_ns=laser.stamp_ns,
            xy=laser.robot_pose[:, :2].copy(),
            notes=notes,
            non_finite_times=laser.non_finite_times,
        )


READER = _CarmenReader()
