"""A place memory rebuilt from a state file's place section, every value checked first.

The section is treated as hostile: its metadata's types, the parameters, the arrays' dtypes
and shapes against the metadata, the efficacies within ``[y0 - 1/alpha, y0]``, the places'
bins distinct and within the limits, the visits distinct and earlier than the clock, the
held scans only while the tolerance is unset; the memory the budget asks for is checked
before it is allocated. Any problem is a :class:`~habsom.core.place.PlaceStateError`
naming it, and nothing is built.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from habsom.core.place import PlaceMemory

__all__ = ["ARRAYS", "rebuild"]

#: The arrays of a place section and their dtypes.
ARRAYS = {
    "efficacy": np.float64,
    "keys": np.int64,
    "visits": np.int64,
    "pending_winners": np.int64,
    "pending_keys": np.float64,
    "pending_forget": np.bool_,
    "ring": np.float64,
    "last_key": np.float64,
}


def _int(meta: dict[str, Any], name: str, low: int = 0) -> int:
    v = meta.get(name)
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise ValueError(f"{name}={v!r} must be an integer of at least {low}")
    return v


def _arrays(arrays: dict[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    if set(arrays) != set(ARRAYS):
        raise ValueError(f"expected arrays {sorted(ARRAYS)}, found {sorted(arrays)}")
    for name, dtype in ARRAYS.items():
        if arrays[name].dtype != np.dtype(dtype):
            raise ValueError(f"{name} has dtype {arrays[name].dtype}, expected {np.dtype(dtype)}")
    return arrays


def _check_shapes(a: dict[str, NDArray[Any]], n_units: int, k: int, max_places: int) -> int:
    used = len(a["visits"])
    shapes = {
        "efficacy": (used, n_units),
        "keys": (used, k),
        "visits": (used,),
        "pending_keys": (len(a["pending_winners"]), k),
        "pending_forget": (len(a["pending_winners"]),),
        "last_key": (min(len(a["last_key"]), 1), k),
    }
    for name, shape in shapes.items():
        if a[name].shape != shape:
            raise ValueError(f"{name} has shape {a[name].shape}, expected {shape}")
    if used > max_places:
        raise ValueError(f"{used} places held, more than the budget's {max_places}")
    return used


def _check_places(mem: PlaceMemory, a: dict[str, NDArray[Any]], clock: int) -> None:
    from habsom.core.place import PLACE_LIMIT

    p, tol = mem.params, mem.tolerance
    y = a["efficacy"]
    if not (np.isfinite(y).all() and ((y >= p.floor) & (y <= p.y0)).all()):
        raise ValueError(f"efficacy must hold numbers in [{p.floor:.6g}, {p.y0:g}]")
    keys, visits = a["keys"], a["visits"]
    if len(keys) and tol is None:
        raise ValueError("places are held but no tolerance is set")
    if len(keys):
        assert tol is not None
        bound = math.floor(PLACE_LIMIT / tol) + 1
        if (np.abs(keys[:, :2]) > bound).any():
            raise ValueError(f"keys hold bins beyond +-{bound}")
        if p.kind == "pose" and ((keys[:, 2] < 0) | (keys[:, 2] >= p.heading_bins)).any():
            raise ValueError(f"keys hold heading bins outside [0, {p.heading_bins})")
        if len(np.unique(keys, axis=0)) != len(keys):
            raise ValueError("keys hold one place twice")
    if ((visits < 0) | (visits >= max(clock, 1))).any() or len(np.unique(visits)) != len(visits):
        raise ValueError(f"visits must be distinct learning steps in [0, clock={clock})")


def _check_pending(mem: PlaceMemory, a: dict[str, NDArray[Any]]) -> None:
    from habsom.core.place import PLACE_LIMIT

    w, keys = a["pending_winners"], a["pending_keys"]
    if not len(w):
        return
    if mem.tolerance is not None or len(w) >= mem.params.calibration:
        raise ValueError(
            "held scans are only kept, fewer than calibration, while no tolerance is set"
        )
    if ((w < 0) | (w >= mem.n_units)).any():
        raise ValueError(f"pending_winners must be unit ids in [0, {mem.n_units})")
    if not (np.isfinite(keys).all() and (np.abs(keys) <= PLACE_LIMIT).all()):
        raise ValueError(f"pending_keys must be finite keys within +-{PLACE_LIMIT:g}")


def _check_ring(mem: PlaceMemory, a: dict[str, NDArray[Any]]) -> None:
    from habsom.core.place import PLACE_LIMIT

    ring, last = a["ring"], a["last_key"]
    if ring.ndim != 1 or len(ring) >= mem.params.smooth:
        raise ValueError(f"ring must hold fewer than smooth={mem.params.smooth} readouts")
    if not (np.isfinite(ring).all() and ((ring >= 0) & (ring <= 1)).all()):
        raise ValueError("ring must hold readouts in [0, 1]")
    if len(ring) and not len(last):
        raise ValueError("ring holds readouts but last_key no key")
    if not (np.isfinite(last).all() and (np.abs(last) <= PLACE_LIMIT).all()):
        raise ValueError(f"last_key must be a finite key within +-{PLACE_LIMIT:g}")


def rebuild(
    cls: type[PlaceMemory], meta: dict[str, Any], arrays: dict[str, NDArray[Any]]
) -> PlaceMemory:
    """A memory from a place section (module docstring); ``ValueError`` naming the problem."""
    from habsom.core.place import MIN_TOLERANCE, PLACE_LIMIT, PlaceParams, _Pending

    if not isinstance(meta, dict) or not isinstance(meta.get("params"), dict):
        raise ValueError("the place metadata holds no params")
    p = PlaceParams(**meta["params"])
    n_units = _int(meta, "n_units", 1)
    clock, evicted = _int(meta, "clock"), _int(meta, "evicted")
    tol = meta.get("tolerance")
    if tol is not None and (
        isinstance(tol, bool)
        or not isinstance(tol, (int, float))
        or not MIN_TOLERANCE <= tol <= PLACE_LIMIT
    ):
        raise ValueError(
            f"tolerance={tol!r} must be None or a number in [{MIN_TOLERANCE:g}, {PLACE_LIMIT:g}]"
        )
    if p.tolerance != "auto" and tol != p.tolerance:
        raise ValueError(f"tolerance={tol!r} differs from the fixed tolerance={p.tolerance!r}")
    a = _arrays(arrays)
    if p.budget // n_units < 1:
        raise ValueError(f"budget={p.budget} holds no place of n_units={n_units}")
    used = _check_shapes(a, n_units, p.key_dim, p.budget // n_units)
    mem = cls.__new__(cls)
    mem._init(p, n_units)  # checks the memory the budget asks for before allocating it
    mem._tol = None if tol is None else float(tol)
    _check_places(mem, a, clock)
    _check_pending(mem, a)
    _check_ring(mem, a)
    mem._y[:used] = a["efficacy"]
    mem._keys[:used] = a["keys"]
    mem._visit[:used] = a["visits"]
    order = np.argsort(a["visits"], kind="stable")
    mem._slots = OrderedDict((tuple(int(v) for v in a["keys"][s]), int(s)) for s in order)
    mem._clock, mem.evicted = clock, evicted
    mem._pending = _Pending(
        [int(v) for v in a["pending_winners"]],
        list(np.array(a["pending_keys"], dtype=np.float64)),
        [bool(v) for v in a["pending_forget"]],
    )
    mem._ring = [float(v) for v in a["ring"]]
    mem._last = np.array(a["last_key"][0], dtype=np.float64) if len(a["last_key"]) else None
    return mem
