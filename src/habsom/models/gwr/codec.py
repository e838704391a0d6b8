"""The GWR's state codec: arrays and metadata checked and turned back into a network.

Everything is validated before anything is built, the memory the network needs included
(:func:`check_capacity`, before any allocation): a hostile or inconsistent state gives a
``ValueError`` naming the first problem (the state-file layer turns it into a
:class:`~habsom.errors.StateFileError`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.memory import check_memory
from habsom.core.params import Interval, Param, value_of
from habsom.core.readout import ST_COUNT, ST_SCALE, residual_state_from, residual_state_size
from habsom.errors import ParameterError
from habsom.models.gwr import _kernels as K
from habsom.models.gwr.params import GWRParams

if TYPE_CHECKING:
    from habsom.models.gwr.model import GrowingNoveltyFilter

__all__ = ["check_capacity", "decode", "state_bytes"]

_ARRAYS = ("node_ids", "weights", "efficacy", "edges", "calibration")
_MANY = 1 << 62
#: The metadata's numbers beside the parameters (what ``state_meta`` writes).
_DIM = Param("dim", "input length", (Interval(int, 1, 1 << 20),))
_COUNTS = {
    k: Param(k, "a count", (Interval(int, 0, _MANY),))
    for k in (
        "n_learned",
        "insertions",
        "removals",
        "insertions_refused",
        "scale_count",
        "residual_count",
    )
}
_A_T = Param("activity_threshold_value", "a calibrated a_T", (Interval(float, 0, 1, "right"),))
_SCALE = Param("scale", "a learned distance scale", (Interval(float, 0),))


def state_bytes(dim: int, params: GWRParams) -> int:
    """The bytes a network of ``dim`` inputs and these parameters allocates: its state's two
    flat arrays (:func:`~habsom.models.gwr._kernels.new_state`: ``max_nodes`` squared edge
    ages, ``max_nodes`` times ``dim`` weights and their companions), ``alive`` and the
    readout's fresh ring."""
    M = params.max_nodes
    nbuf = max(params.calibration_window - 1, 1)
    nring = params.scale_window if params.readout.auto else 0
    floats = dim * M + K.N_PARAMS + K.N_ST + M + nbuf + dim + nring + 3 * M + 4 + dim
    floats += residual_state_size(params.readout, dim)
    ints = K.N_HEADER + K.N_COUNTERS + 2 * M + 3 + M * M
    return 8 * (floats + ints + nring) + M


def check_capacity(dim: int, params: GWRParams) -> None:
    """Raise :class:`~habsom.errors.CapacityError` before a network that would not fit in
    memory is allocated."""
    check_memory(f"a GWR of max_nodes={params.max_nodes}, dim={dim}", state_bytes(dim, params))


def _get(meta: dict[str, Any], param: Param) -> Any:
    try:
        return value_of(meta, param)
    except ParameterError as exc:
        raise ValueError(f"state: {exc}") from None


def _int(meta: dict[str, Any], key: str, low: int, high: int) -> int:
    value: int = _get(meta, Param(key, "", (Interval(int, low, high),)))
    return value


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
    dim: int = _get(meta, _DIM)
    check_capacity(dim, params)
    ids = np.asarray(arrays["node_ids"])
    w = np.asarray(arrays["weights"])
    h = np.asarray(arrays["efficacy"])
    edges = np.asarray(arrays["edges"])
    calib = np.asarray(arrays["calibration"])
    if ids.dtype.kind not in "iu" or ids.ndim != 1 or not 2 <= ids.size <= M:
        raise ValueError(f"state: node_ids must be 2 to {M} integers")
    if np.any(ids < 0) or np.any(ids >= M) or np.any(np.diff(ids) <= 0):
        raise ValueError(f"state: node_ids must be ascending, unique, in [0, {M})")
    ids = ids.astype(np.int64)
    n = ids.size
    if w.dtype != np.float64 or w.shape != (n, dim) or not np.isfinite(w).all():
        raise ValueError(f"state: weights must be finite float64 of shape ({n}, {dim})")
    if h.dtype != np.float64 or h.shape != (n,) or not np.isfinite(h).all():
        raise ValueError(f"state: efficacy must be finite float64 of shape ({n},)")
    try:
        params.check_efficacy(h)
    except ValueError as exc:
        raise ValueError(f"state: {exc}") from None
    if edges.dtype.kind not in "iu" or edges.ndim != 2 or edges.shape[1] != 3:
        raise ValueError("state: edges must be an integer array of rows (i, j, age)")
    i, j, a = (edges[:, k].astype(np.int64) for k in range(3))
    ok = (i >= 0) & (i < j) & (j < M)
    if not ok.all() or not (_alive(ids, i) and _alive(ids, j)):
        raise ValueError("state: every edge must join two live nodes, i < j")
    if np.any(a < 0) or np.any(a > params.max_age):
        raise ValueError(f"state: edge ages must lie in [0, {params.max_age}]")
    if np.unique(i * M + j).size != i.size:
        raise ValueError("state: an edge is listed twice")
    hi = _int(meta, "slots_used", int(ids[-1]) + 1, M)
    n_learned: int = _get(meta, _COUNTS["n_learned"])
    if n_learned > 0 and np.isin(ids, np.concatenate([i, j]), invert=True).any():
        raise ValueError("state: a node has no edge (the network removes such nodes)")
    counts = [_get(meta, _COUNTS[k]) for k in ("insertions", "removals", "insertions_refused")]
    W = params.calibration_window
    seen = _int(meta, "calibration_seen", 0, W if params.calibrates else 0)
    nb = max(W - 1, 1)
    if calib.dtype != np.float64 or calib.shape != (nb + dim,):
        raise ValueError(f"state: calibration must be float64 of length {nb + dim}")
    if not np.isfinite(calib).all():
        raise ValueError("state: calibration holds NaN or infinite values")
    a_t = None
    if params.calibrates and seen >= W:
        a_t = _get(meta, _A_T)
    ring, seen_d, scale = _scale(meta, arrays, params)
    rs = _residual(meta, arrays, params, dim)

    obj = cls.__new__(cls)
    obj._allocate(dim, params)
    obj._wt[:, ids] = w.T
    obj._h[ids] = h
    obj._alive[ids] = True
    obj._age[i, j] = a
    obj._age[j, i] = a
    np.add.at(obj._deg, i, 1)
    np.add.at(obj._deg, j, 1)
    cnt = obj._cnt
    cnt[K.C_HI] = hi
    cnt[K.C_ALIVE] = n
    cnt[K.C_INSERTED], cnt[K.C_REMOVED], cnt[K.C_REFUSED] = counts
    cnt[K.C_SEEN] = seen
    obj._buf[:] = calib[:nb]
    obj._prev[:] = calib[nb:]
    if a_t is not None:
        obj._p[K.P_AT] = a_t
    if ring is not None:
        if scale is not None:
            obj._st[ST_SCALE] = scale
        obj._st[ST_COUNT] = seen_d
        obj._ring[:] = ring
    if rs is not None:
        obj._rs[:] = rs
    obj.n_learned = n_learned
    return obj


def _scale(
    meta: dict[str, Any], arrays: dict[str, NDArray[Any]], params: GWRParams
) -> tuple[NDArray[np.float64] | None, int, float | None]:
    """An automatic distance scale's ring, count and scale from the state file (``None``, 0,
    ``None`` for a fixed scale)."""
    if not params.readout.auto:
        if "scale_ring" in arrays:
            raise ValueError("state: a scale_ring for a fixed scale")
        return None, 0, None
    seen_d: int = _get(meta, _COUNTS["scale_count"])
    ring = np.asarray(arrays.get("scale_ring"))
    if ring.dtype != np.float64 or ring.shape != (params.scale_window,):
        raise ValueError(f"state: scale_ring must be float64 of shape ({params.scale_window},)")
    if not np.isfinite(ring).all() or (ring < 0).any():
        raise ValueError("state: scale_ring must hold non-negative finite distances")
    scale: float | None = _get(meta, _SCALE) if seen_d else None
    return ring, seen_d, scale


def _residual(
    meta: dict[str, Any], arrays: dict[str, NDArray[Any]], params: GWRParams, dim: int
) -> NDArray[np.float64] | None:
    """A range readout's per-input scale state from the state file (``None``: the readout has
    none, or a fixed one, which the parameters give)."""
    r = params.readout
    names = ("residual_scale", "residual_ring")
    if not (r.auto and r.ranged):
        if any(k in arrays for k in names):
            raise ValueError("state: residual arrays for a readout that keeps none")
        return None
    want = {"residual_scale": (dim,), "residual_ring": (r.scale_window, dim)}
    for key, shape in want.items():
        a = np.asarray(arrays.get(key))
        if a.dtype != np.float64 or a.shape != shape:
            raise ValueError(f"state: {key} must be float64 of shape {shape}")
    count: int = _get(meta, _COUNTS["residual_count"])
    try:
        return residual_state_from(count, arrays["residual_scale"], arrays["residual_ring"])
    except ValueError as exc:
        raise ValueError(f"state: {exc}") from None


def _alive(ids: NDArray[np.int64], k: NDArray[np.int64]) -> bool:
    """Whether every index of ``k`` is one of the ascending ``ids``."""
    at = np.minimum(np.searchsorted(ids, k), ids.size - 1)
    return bool((ids[at] == k).all())
