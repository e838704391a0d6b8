"""The SOM's state files: checks every array and parameter before a filter is rebuilt.

:mod:`habsom.state` owns the file format; this module reads what it found for the SOM.
Everything is checked before anything is allocated: the map's size and input length
against the memory the filter needs (:func:`check_capacity`), the parameters against their
table, and the efficacies against the range the parameters keep them in.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.inputs import INPUT_LIMIT
from habsom.core.memory import check_memory
from habsom.core.params import Interval, Param, value_of
from habsom.core.readout import residual_state_from, residual_state_size
from habsom.models.som import _kernels as K
from habsom.models.som.params import FilterParams

if TYPE_CHECKING:
    from habsom.models.som.model import NoveltyFilter

__all__ = ["check_capacity", "filter_from_state", "state_bytes"]

_SIZE = (Interval(int, 1, 1 << 24),)
_COUNT = (Interval(int, 0, 1 << 62),)
#: The metadata's numbers beside the parameters (what ``state_meta`` writes).
_META = {
    "rows": Param("rows", "map rows", _SIZE),
    "cols": Param("cols", "map columns", _SIZE),
    "dim": Param("dim", "input length", _SIZE),
    "n_learned": Param("n_learned", "learning steps taken", _COUNT),
    "scale_count": Param("scale_count", "distances an automatic scale recorded", _COUNT),
    "residual_count": Param(
        "residual_count", "residuals a range readout's automatic scale recorded", _COUNT
    ),
}
_SCALE = Param("scale", "a learned distance scale", (Interval(float, 0, INPUT_LIMIT),))


def state_bytes(dim: int, units: int, params: FilterParams, *, initial: bool = False) -> int:
    """The bytes a filter of ``units`` units and ``dim`` inputs allocates: its state's two flat
    arrays (:func:`~habsom.models.som._kernels.new_state`), and with ``initial`` the random
    weights and resting efficacies a new filter starts from."""
    window = params.scale_window if params.readout.auto else 0
    floats = dim * units + K.N_PARAMS + K.A_RING + window + 4 * units + 1 + dim
    floats += residual_state_size(params.readout, dim)
    ints = K.N_HEADER + units + 1
    start = dim * units + units if initial else 0
    return 8 * (floats + ints + start)


def check_capacity(
    dim: int, rows: int, cols: int, params: FilterParams, *, initial: bool = False
) -> None:
    """Raise :class:`~habsom.errors.CapacityError` before a filter that would not fit in
    memory is allocated."""
    check_memory(
        f"a map of {rows} x {cols} units, dim={dim}",
        state_bytes(dim, rows * cols, params, initial=initial),
    )


def filter_from_state(meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> NoveltyFilter:
    rows, cols, dim = (value_of(meta, _META[k]) for k in ("rows", "cols", "dim"))
    n = value_of(meta, _META["n_learned"])
    raw = meta.get("params")
    if not isinstance(raw, dict):
        raise ValueError("metadata has no 'params' object")
    try:
        params = FilterParams(**raw)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"invalid parameters: {exc}") from None
    check_capacity(dim, rows, cols, params)
    r = params.readout
    # A state from before match-aware readouts: an automatic scale that knows nothing.
    legacy = r.auto and "scale_ring" not in arrays and "scale_count" not in meta
    want: dict[str, tuple[int, ...]] = {"weights": (rows, cols, dim), "efficacy": (rows, cols)}
    if r.auto and not legacy:
        want["scale_ring"] = (int(r.scale_window),)
    if r.auto and r.ranged:
        want["residual_scale"] = (dim,)
        want["residual_ring"] = (int(r.scale_window), dim)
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
    params.check_efficacy(arrays["efficacy"], unit_stimulus=params.stimulus == "unit")
    aux = None
    if r.auto:
        seen = 0 if legacy else value_of(meta, _META["scale_count"])
        s = np.nan
        if seen:
            try:
                s = value_of(meta, _SCALE)
            except ValueError:
                raise ValueError(
                    f"scale={meta.get('scale')!r} must be a distance once {seen} have been recorded"
                ) from None
        ring = np.zeros(int(r.scale_window)) if legacy else arrays["scale_ring"]
        if (ring < 0).any():
            raise ValueError("scale_ring holds negative distances")
        head = np.zeros(K.A_RING)
        head[K.A_SCALE], head[K.A_COUNT] = float(s), float(seen)
        aux = np.concatenate([head, ring])
    rs = _residual_state(meta, arrays) if r.auto and r.ranged else None
    from habsom.models.som.model import NoveltyFilter

    obj = NoveltyFilter.__new__(NoveltyFilter)
    obj._init_state(arrays["weights"], arrays["efficacy"], params, n, aux, rs)
    return obj


def _residual_state(meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """A range readout's per-input scale state ``rs`` from its (shape-checked) arrays."""
    return residual_state_from(
        value_of(meta, _META["residual_count"]), arrays["residual_scale"], arrays["residual_ring"]
    )
