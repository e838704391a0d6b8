"""The SOM's state files: checks every array and parameter before a filter is rebuilt.

:mod:`habsom.state` owns the file format; this module reads what it found for the SOM.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.inputs import INPUT_LIMIT
from habsom.models.som import _kernels as K
from habsom.models.som.params import FilterParams

if TYPE_CHECKING:
    from habsom.models.som.model import NoveltyFilter

__all__ = ["filter_from_state"]


def filter_from_state(meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> NoveltyFilter:
    def count(key: str, low: int, high: int) -> int:
        v = meta.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
            raise ValueError(f"{key}={v!r} must be an integer in {low}..{high}")
        return v

    rows, cols, dim = (count(k, 1, 1 << 24) for k in ("rows", "cols", "dim"))
    n = count("n_learned", 0, 1 << 62)
    raw = meta.get("params")
    if not isinstance(raw, dict):
        raise ValueError("metadata has no 'params' object")
    try:
        params = FilterParams(**raw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"invalid parameters: {exc}") from None
    r = params.readout
    if r.auto and "scale_ring" not in arrays and "scale_count" not in meta:
        # A state from before match-aware readouts: an automatic scale that knows nothing.
        arrays = {**arrays, "scale_ring": np.zeros(int(r.scale_window))}
    want: dict[str, tuple[int, ...]] = {"weights": (rows, cols, dim), "efficacy": (rows, cols)}
    if r.auto:
        want["scale_ring"] = (int(r.scale_window),)
    if set(arrays) != set(want):
        raise ValueError(f"expected arrays {sorted(want)}, found {sorted(arrays)}")
    for key, shape in want.items():
        a = arrays[key]
        if a.dtype != np.float64:
            raise ValueError(f"{key} has dtype {a.dtype}, expected float64")
        if a.shape != shape:
            raise ValueError(f"{key} has shape {a.shape}, metadata says {shape}")
        if not (np.abs(a) <= INPUT_LIMIT).all():
            raise ValueError(f"{key} holds NaN, infinite or out-of-range values")
    aux = None
    if r.auto:
        seen = count("scale_count", 0, 1 << 62) if "scale_count" in meta else 0
        s = meta.get("scale")
        if seen == 0:
            s = np.nan
        elif isinstance(s, bool) or not isinstance(s, (int, float)) or not 0 <= s <= INPUT_LIMIT:
            raise ValueError(f"scale={s!r} must be a distance once {seen} have been recorded")
        ring = arrays["scale_ring"]
        if (ring < 0).any():
            raise ValueError("scale_ring holds negative distances")
        head = np.zeros(K.A_RING)
        head[K.A_SCALE], head[K.A_COUNT] = float(s), float(seen)
        aux = np.concatenate([head, ring])
    from habsom.models.som.model import NoveltyFilter

    obj = NoveltyFilter.__new__(NoveltyFilter)
    obj._init_state(arrays["weights"], arrays["efficacy"], params, n, aux)
    return obj
