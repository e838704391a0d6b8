"""The reader interface and registry: a new format is one module with a ``READER``.

A reader is any object with a ``name``, a ``sniff(path) -> bool`` that looks at a file cheaply,
and a ``read(path, options) -> ScanLog``. :func:`read_log` picks the first reader whose
``sniff`` says yes (or the one named), imports it only then (so ``rosbags`` is imported only
for bags) and turns any failure inside a third-party parser into an
:class:`~habsom.errors.InputError` naming the file.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, TypeVar

from habsom import defaults
from habsom.errors import InputError, MissingExtraError
from habsom.io.log import Kind, ScanLog

__all__ = [
    "FORMATS",
    "ReadOptions",
    "Reader",
    "detect_format",
    "guarded",
    "read_checked",
    "read_log",
]

T = TypeVar("T")

#: Format name -> module holding its ``READER``, in the order they are sniffed.
FORMATS: dict[str, str] = {
    "ros": "habsom.io.rosbag",
    "uci": "habsom.io.uci",
    "carmen": "habsom.io.carmen",
    "csv": "habsom.io.csvlog",
}


@dataclass(frozen=True)
class ReadOptions:
    """Options a reader may use; each ignores those that do not apply to its format.

    Attributes
    ----------
    topics : tuple of str
        Topics to read (ROS); empty: every ``sensor_msgs/Range`` or ``LaserScan`` topic.
    odom_topic : str, optional
        ``nav_msgs/Odometry`` topic (ROS); by default the only one, if there is one.
    sectors : int, default=16
        Sectors a ``LaserScan`` is reduced to (the paper's 16 sonars).
    kind : {"ranges", "inputs"}, optional
        Force the meaning of CSV values; by default ``range_*`` / ``sonar_*`` columns are
        ranges in metres and anything else is already normalised input.
    time_column : str, optional
        The time column of a CSV (seconds), by name or position; by default ``time_s``,
        ``time`` or ``t``.
    range_columns : tuple of str
        The scan columns of a CSV (ranges in metres, unless ``kind="inputs"``): names,
        globs (``"front*"``) or position ranges (``"1-16"``, from 0, ends included); by
        default the ``range_*`` / ``sonar_*`` / ``input_*`` columns.
    progress : callable, optional
        Called as ``progress(done, total)`` while a reader that knows its size reads (the
        messages of a bag), so that a long read can show how far it has got.
    """

    topics: tuple[str, ...] = ()
    odom_topic: str | None = None
    sectors: int = defaults.SECTORS
    kind: Kind | None = None
    time_column: str | None = None
    range_columns: tuple[str, ...] = ()
    progress: Callable[[int, int], None] | None = field(default=None, compare=False)


class Reader(Protocol):
    """What a format module's ``READER`` provides."""

    name: str

    def sniff(self, path: Path) -> bool:
        """Whether ``path`` looks like this format (cheap: name and first bytes only)."""
        ...

    def read(self, path: Path, options: ReadOptions) -> ScanLog:
        """Read the whole log; raise :class:`~habsom.errors.InputError` if it cannot."""
        ...


def _reader(name: str) -> Reader:
    try:
        module = importlib.import_module(FORMATS[name])
    except KeyError:
        raise InputError(f"unknown format {name!r}; known: {', '.join(FORMATS)}") from None
    except ImportError as exc:
        raise MissingExtraError.of(name, f"the {name} format needs {exc.name}") from None
    reader: Reader = module.READER
    return reader


def detect_format(path: str | os.PathLike[str]) -> str:
    """The name of the first format whose reader recognises ``path``."""
    from habsom.io.files import check_input

    p = check_input(path)  # a stream is refused before anything is opened
    for name in FORMATS:
        if _sniffer(name)(p):
            return name
    raise InputError(f"{p}: not a format habsom reads ({', '.join(FORMATS)})")


def _sniffer(name: str) -> _Sniff:
    # Sniffers need no optional dependency: each format module keeps ``sniff`` import-light,
    # but importing the module may still fail (rosbags missing), so sniff ROS by bytes here.
    if name == "ros":
        from habsom.io.sniff import looks_like_ros

        return looks_like_ros
    return _reader(name).sniff


class _Sniff(Protocol):
    def __call__(self, path: Path) -> bool: ...


def read_log(
    path: str | os.PathLike[str], fmt: str = "auto", options: ReadOptions | None = None
) -> ScanLog:
    """Read a log of scans in any known format.

    Parameters
    ----------
    path : path-like
        A file (CSV, UCI ``.data``, ROS 1 ``.bag``, bare ``.mcap``, ``.db3``) or a ROS 2 bag
        directory; a stream (a FIFO, a device) is refused (read it through
        :func:`habsom.io.files.input_path`).
    fmt : str, default="auto"
        A name from :data:`FORMATS`, or ``"auto"`` to sniff.
    options : ReadOptions, optional

    Raises
    ------
    InputError
        Missing, malformed or truncated input, or a stream, with the file named, never a
        bare traceback.

    Warns
    -----
    TimeWarning
        Once per kind of broken time the log holds (:mod:`habsom.io.times`).
    """
    from habsom.io.files import check_input

    p = check_input(path)
    name = detect_format(p) if fmt == "auto" else fmt
    return read_checked(p, name, options or ReadOptions())


def read_checked(path: Path, name: str, options: ReadOptions) -> ScanLog:
    """The whole log read by the reader ``name``, its times checked: one
    :class:`~habsom.errors.TimeWarning` per kind of broken time (:mod:`habsom.io.times`)."""
    from habsom.io.times import check_times

    reader = _reader(name)
    log = guarded(path, name, lambda: reader.read(path, options))
    check_times(log.stamp_ns, path.name, non_finite=log.non_finite_times)
    return log


def guarded(path: Path, name: str, work: Callable[[], T]) -> T:
    """``work()``, with a third-party parser's failure on a malformed file turned into an
    :class:`~habsom.errors.InputError` naming ``path``."""
    try:
        return work()
    except (InputError, ImportError):
        raise
    except MemoryError:
        raise InputError(f"{path}: too large to read into memory") from None
    except Exception as exc:  # a third-party parser's own failure on a malformed file
        what = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise InputError(f"{path}: cannot read as {name} ({what})") from None
