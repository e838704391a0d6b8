"""The memory a model may allocate: its arrays' size checked before anything is allocated.

A model's parameters size its arrays (a map's units times its input length, a network's
``max_nodes`` squared), and those parameters can come from a hostile state file or a typo.
:func:`check_memory` compares the bytes a model is about to allocate with what this machine
can give (:func:`memory_budget`) and raises :class:`~habsom.errors.CapacityError` before the
allocation, instead of a bare ``MemoryError`` after a partial one, or the kernel's
out-of-memory killer.

The budget is the least of the memory the system reports available now
(``MemAvailable`` on Linux, the free physical pages elsewhere), the process's
address-space and data limits (``ulimit -v``, ``ulimit -d``), and a cgroup's memory limit
(a container) less what the cgroup already uses; when none of them can be read, the
physical memory of the machine.
"""

from __future__ import annotations

import os
from pathlib import Path

from habsom.errors import CapacityError

__all__ = ["check_memory", "memory_budget"]

_UNLIMITED = 1 << 62


def _meminfo_available() -> int | None:
    try:
        text = Path("/proc/meminfo").read_text(encoding="ascii", errors="replace")
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("MemAvailable:"):
            parts = line.split()
            if len(parts) >= 2 and parts[1].isdigit():
                return int(parts[1]) * 1024
    return None


def _sysconf(name: str) -> int | None:
    try:
        pages, size = os.sysconf(name), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
    return pages * size if pages > 0 and size > 0 else None


def _rlimit() -> int | None:
    try:
        import resource
    except ImportError:  # not on Windows
        return None
    found = []
    for which in ("RLIMIT_AS", "RLIMIT_DATA"):
        if hasattr(resource, which):
            soft = resource.getrlimit(getattr(resource, which))[0]
            if soft != resource.RLIM_INFINITY and soft > 0:
                found.append(soft)
    return min(found) if found else None


def _read_int(path: Path) -> int | None:
    try:
        text = path.read_text(encoding="ascii", errors="replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_room() -> int | None:
    """A cgroup's memory limit less its usage (v2, then v1); ``None`` without a limit."""
    root = Path("/sys/fs/cgroup")
    for limit, usage in (
        (root / "memory.max", root / "memory.current"),
        (root / "memory" / "memory.limit_in_bytes", root / "memory" / "memory.usage_in_bytes"),
    ):
        cap = _read_int(limit)  # "max" (v2) reads as None: no limit
        if cap is not None and cap < _UNLIMITED:
            return max(cap - (_read_int(usage) or 0), 0)
    return None


def memory_budget() -> int:
    """The bytes a model may allocate now (module docstring): at least one page."""
    available = _meminfo_available() or _sysconf("SC_AVPHYS_PAGES") or _sysconf("SC_PHYS_PAGES")
    limits = [v for v in (available, _rlimit(), _cgroup_room()) if v is not None]
    return max(min(limits), 4096) if limits else _UNLIMITED


def _size(n: int) -> str:
    for unit, k in (("EiB", 60), ("PiB", 50), ("TiB", 40), ("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << k:
            return f"{n / (1 << k):.3g} {unit}"
    return f"{n} bytes"


def check_memory(what: str, nbytes: int) -> None:
    """Raise :class:`~habsom.errors.CapacityError` when ``nbytes`` exceed the budget.

    Parameters
    ----------
    what : str
        What would be allocated, with the parameters that size it (the message says it),
        e.g. ``"a GWR of max_nodes=20000, dim=4"``.
    nbytes : int
        The bytes it needs.

    Examples
    --------
    >>> check_memory("a map of 10 x 10 units, dim=16", 13_000)
    >>> check_memory("a GWR of max_nodes=2**24", 1 << 61)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    habsom.errors.CapacityError: a GWR of max_nodes=2**24 needs 2 EiB of memory; ...
    """
    budget = memory_budget()
    if nbytes > budget:
        raise CapacityError(
            f"{what} needs {_size(nbytes)} of memory; this machine can give {_size(budget)}"
            " now (lower the parameters that size it)"
        )
