"""The GWR's state codec: arrays and metadata checked and turned back into a network.

Everything is validated before anything is built: a hostile or inconsistent state gives a
``ValueError`` naming the first problem (the state-file layer turns it into a
:class:`~habsom.errors.StateFileError`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.readout import ST_COUNT, ST_SCALE
from habsom.models.gwr import _kernels as K
from habsom.models.gwr.params import GWRParams

if TYPE_CHECKING:
    from habsom.models.gwr.model import GrowingNoveltyFilter

__all__ = ["decode"]

_ARRAYS = ("node_ids", "weights", "efficacy", "edges", "calibration")


def _int(meta: dict[str, Any], key: str, low: int, high: int) -> int:
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"state: {key}={value!r} must be an integer in [{low}, {high}]")
    return value


def _float(meta: dict[str, Any], key: str) -> float:
    value = meta.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"state: {key}={value!r} must be a finite number")
    return float(value)


def decode(
    cls: type[GrowingNoveltyFilter], meta: dict[str, Any], arrays: dict[str, NDArray[Any]]
) -> GrowingNoveltyFilter:
    """A network from its metadata and arrays (see ``GrowingNoveltyFilter.state_arrays``)."""
    missing = [k for k in _ARRAYS if k not in arrays]
    if missing:
        raise ValueError(f"state: missing arrays {missing}")
    raw = meta.get("params")
    if not isinstance(raw, dict):
        raise ValueError("state: params must be a mapping")
    try:
        params = GWRParams(**raw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"state: bad parameters ({exc})") from None
    M = params.max_nodes
    dim = _int(meta, "dim", 1, 1 << 20)
    ids = np.asarray(arrays["node_ids"])
    w = np.asarray(arrays["weights"])
    h = np.asarray(arrays["efficacy"])
    edges = np.asarray(arrays["edges"])
    calib = np.asarray(arrays["calibration"])
    if ids.dtype.kind not in "iu" or ids.ndim != 1 or not 2 <= ids.size <= M:
        raise ValueError(f"state: node_ids must be 2 to {M} integers")
    if np.any(ids < 0) or np.any(ids >= M) or np.any(np.diff(ids) <= 0):
        raise ValueError(f"state: node_ids must be ascending, unique, in [0, {M})")
    n = ids.size
    if w.dtype != np.float64 or w.shape != (n, dim) or not np.isfinite(w).all():
        raise ValueError(f"state: weights must be finite float64 of shape ({n}, {dim})")
    lo = params.y0 - 1.0 / params.alpha
    if h.dtype != np.float64 or h.shape != (n,) or not np.isfinite(h).all():
        raise ValueError(f"state: efficacy must be finite float64 of shape ({n},)")
    if np.any(h < lo - 1e-12) or np.any(h > params.y0 + 1e-12):
        raise ValueError(f"state: efficacy outside [{lo:.6g}, {params.y0:.6g}]")
    if edges.dtype.kind not in "iu" or edges.ndim != 2 or edges.shape[1] != 3:
        raise ValueError("state: edges must be an integer array of rows (i, j, age)")
    live = np.zeros(M, dtype=np.bool_)
    live[ids] = True
    i, j, a = (edges[:, k].astype(np.int64) for k in range(3))
    ok = (i >= 0) & (i < j) & (j < M)
    if not ok.all() or not (live[i[ok]].all() and live[j[ok]].all()):
        raise ValueError("state: every edge must join two live nodes, i < j")
    if np.any(a < 0) or np.any(a > params.max_age):
        raise ValueError(f"state: edge ages must lie in [0, {params.max_age}]")
    hi = _int(meta, "slots_used", int(ids[-1]) + 1, M)
    n_learned = _int(meta, "n_learned", 0, 1 << 62)
    W = params.calibration_window
    seen = _int(meta, "calibration_seen", 0, W if params.calibrates else 0)
    if calib.dtype != np.float64 or calib.shape != (max(W - 1, 1) + dim,):
        raise ValueError(f"state: calibration must be float64 of length {max(W - 1, 1) + dim}")
    if not np.isfinite(calib).all():
        raise ValueError("state: calibration holds NaN or infinite values")
    obj = cls.__new__(cls)
    obj._allocate(dim, params)
    obj._wt[:, ids] = w.T
    obj._h[ids] = h
    obj._alive[ids] = True
    age = obj._age
    if np.any(age[i, j] >= 0) or np.unique(i * M + j).size != i.size:
        raise ValueError("state: an edge is listed twice")
    age[i, j] = a
    age[j, i] = a
    np.add.at(obj._deg, i, 1)
    np.add.at(obj._deg, j, 1)
    if n_learned > 0 and np.any(obj._deg[ids] == 0):
        raise ValueError("state: a node has no edge (the network removes such nodes)")
    cnt = obj._cnt
    cnt[K.C_HI] = hi
    cnt[K.C_ALIVE] = n
    cnt[K.C_INSERTED] = _int(meta, "insertions", 0, 1 << 62)
    cnt[K.C_REMOVED] = _int(meta, "removals", 0, 1 << 62)
    cnt[K.C_REFUSED] = _int(meta, "insertions_refused", 0, 1 << 62)
    cnt[K.C_SEEN] = seen
    nb = max(W - 1, 1)
    obj._buf[:] = calib[:nb]
    obj._prev[:] = calib[nb:]
    done = seen >= int(obj._p[K.P_WINDOW])
    if params.activity_threshold == "auto" and done:
        a_t = _float(meta, "activity_threshold_value")
        if not 0.0 < a_t <= 1.0:
            raise ValueError(f"state: activity_threshold_value={a_t!r} must lie in (0, 1]")
        obj._p[K.P_AT] = a_t
    if params.readout.auto:
        seen_d = _int(meta, "scale_count", 0, 1 << 62)
        ring = np.asarray(arrays.get("scale_ring"))
        if ring.dtype != np.float64 or ring.shape != (params.scale_window,):
            raise ValueError(f"state: scale_ring must be float64 of shape ({params.scale_window},)")
        if not np.isfinite(ring).all() or (ring < 0).any():
            raise ValueError("state: scale_ring must hold non-negative finite distances")
        if seen_d:
            scale = _float(meta, "scale")
            if not scale >= 0.0:
                raise ValueError(f"state: scale={scale!r} must be a distance")
            obj._st[ST_SCALE] = scale
        obj._st[ST_COUNT] = seen_d
        obj._ring[:] = ring
    elif "scale_ring" in arrays:
        raise ValueError("state: a scale_ring for a fixed scale")
    obj.n_learned = n_learned
    return obj
