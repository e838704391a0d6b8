"""The fleet index: one entry per log (its status, result, one-line error), validated by msgspec.

A run writes each log's entry to ``DIR/entries/`` right after the log's result (both
atomically), and gathers them into ``DIR/index.json`` as it goes and at the end. A rerun
trusts an entry only when it says ``done``, its result file is there and it was made with
the same configuration (the same fingerprint); everything else is scored again.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import fields
from pathlib import Path
from typing import Any, Literal

import msgspec

from habsom._atomic import atomic_path
from habsom.errors import HabsomError

__all__ = [
    "INDEX_NAME",
    "SCHEMA_VERSION",
    "FleetError",
    "FleetIndex",
    "LogEntry",
    "Mode",
    "config_fingerprint",
    "read_entry",
    "read_index",
    "result_name",
    "write_entry",
    "write_index",
]

SCHEMA_VERSION = 1
INDEX_NAME = "index.json"
Status = Literal["done", "failed"]
Mode = Literal["frozen", "per-log learning"]


class FleetError(HabsomError, ValueError):
    """A fleet run that cannot go on: an unreadable index, an out folder of another run."""


class LogEntry(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """What became of one log.

    Attributes
    ----------
    log : str
        The log's path, as given.
    status : {"done", "failed"}
    result : str
        The result file, relative to the out folder (written only when done).
    error : str, optional
        The one-line error of a failed log.
    n_scans, n_presented : int
        Scans in the log, and those the model saw.
    mean_novelty, peak_novelty : float, optional
    seconds : float
        Wall time spent on the log (reading, scoring, writing).
    mean_distance : float, optional
        Mean distance of the presented scans to their winners (how far the log lies from
        what the model knows; it does not saturate as the mismatch does).
    out_of_range : float, optional
        Share of the presented scans with every input 0 (nothing within the range
        threshold; :mod:`habsom.pipeline.coverage`).
    """

    log: str
    status: Status
    result: str
    fingerprint: str
    error: str | None = None
    n_scans: int = 0
    n_presented: int = 0
    mean_novelty: float | None = None
    peak_novelty: float | None = None
    seconds: float = 0.0
    mean_distance: float | None = None
    out_of_range: float | None = None


class FleetIndex(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """``DIR/index.json``: the run's mode, its configuration's fingerprint, every log's entry,
    and, for a frozen run, the reference state every log was scored against and the range
    threshold."""

    version: int
    mode: Mode
    fingerprint: str
    logs: list[LogEntry]
    reference: str | None = None
    max_range: float | None = None

    @property
    def n_done(self) -> int:
        """Logs scored."""
        return sum(e.status == "done" for e in self.logs)

    @property
    def n_failed(self) -> int:
        """Logs that failed."""
        return sum(e.status == "failed" for e in self.logs)


def config_fingerprint(config: Any) -> str:
    """A short hash of every option that changes a log's numbers (outputs left out), and of
    the bytes of the state file the run starts from."""
    skip = {"out", "plot", "save"}
    flat = (
        config.options()
        if hasattr(config, "options")
        else {f.name: getattr(config, f.name) for f in fields(config)}
    )
    # the model's parameters hash under their first name, so older folders stay valid
    d = {("filter_params" if k == "model_params" else k): v for k, v in flat.items()}
    d = {k: v for k, v in d.items() if k not in skip}
    text = json.dumps(d, sort_keys=True, default=str)
    h = hashlib.sha256(text.encode())
    if config.state is not None:
        h.update(Path(config.state).read_bytes())
    return h.hexdigest()[:16]


def result_name(log: str, suffix: str = ".csv") -> str:
    """The result file of ``log``: its stem and a hash of its absolute path (logs in other
    folders may share a name), e.g. ``run3-1a2b3c4d.csv``."""
    p = Path(log)
    stem = p.name.split(".")[0] or "log"
    tag = hashlib.sha256(str(p.absolute()).encode()).hexdigest()[:8]
    return f"{stem}-{tag}{suffix}"


#: The folder (in a fleet's out folder) of the logs' entries, one file each.
ENTRIES = "entries"


def _entry_path(out_dir: Path, result: str) -> Path:
    return out_dir / ENTRIES / (Path(result).stem + ".json")


def write_entry(out_dir: Path, entry: LogEntry) -> None:
    """Write one log's entry atomically (after its result)."""
    path = _entry_path(out_dir, entry.result)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_bytes(msgspec.json.encode(entry))


def read_entry(out_dir: Path, result: str) -> LogEntry | None:
    """A log's earlier entry, or ``None`` where there is none or it is unreadable."""
    path = _entry_path(out_dir, result)
    try:
        return msgspec.json.decode(path.read_bytes(), type=LogEntry)
    except (OSError, msgspec.ValidationError, msgspec.DecodeError):
        return None


def write_index(out_dir: Path, index: FleetIndex) -> Path:
    """Write ``DIR/index.json`` atomically."""
    path = out_dir / INDEX_NAME
    with atomic_path(path) as tmp:
        tmp.write_bytes(msgspec.json.format(msgspec.json.encode(index), indent=2))
    return path


def read_index(path: str | Path) -> FleetIndex:
    """Read and validate an index (a folder: its ``index.json``).

    Raises
    ------
    FleetError
        A missing, malformed or invalid index, naming the problem.
    """
    p = Path(path)
    if p.is_dir():
        p = p / INDEX_NAME
    try:
        return msgspec.json.decode(p.read_bytes(), type=FleetIndex)
    except OSError as exc:
        raise FleetError(f"cannot read the fleet index {p}: {exc.strerror}") from None
    except (msgspec.ValidationError, msgspec.DecodeError) as exc:
        raise FleetError(f"{p}: not a fleet index ({exc})") from None
