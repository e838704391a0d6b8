"""The model a run starts from, and its time constants in presentations."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.protocol import NoveltyModel
from habsom.errors import InputError, ParameterError
from habsom.pipeline.config import ScoreConfig
from habsom.timebase import TimeBase

__all__ = ["apply_time_base", "build_model", "measured_rate", "measured_spacing", "stream_model"]


def apply_time_base(
    taus: dict[str, float | None],
    base: TimeBase,
    *,
    rate: float | None,
    spacing: float | None,
) -> dict[str, float]:
    """The time constants given (``None``: not given), converted to presentations."""
    from habsom.timebase import to_presentations

    return {
        k: to_presentations(v, base, rate=rate, spacing=spacing)
        for k, v in taus.items()
        if v is not None
    }


def measured_rate(stamp_ns: NDArray[np.int64] | None) -> float | None:
    """Presentations per second from their times (the median interval), if it can be told."""
    if stamp_ns is None or len(stamp_ns) < 2:
        return None
    dt = float(np.median(np.diff(stamp_ns))) / 1e9
    return 1.0 / dt if dt > 0 else None


def measured_spacing(dist: NDArray[np.float64] | None) -> float | None:
    """Metres per presentation from the path length, if it can be told."""
    if dist is None or len(dist) < 2 or dist[-1] <= dist[0]:
        return None
    return float(dist[-1] - dist[0]) / (len(dist) - 1)


def build_model(
    config: ScoreConfig, dim: int, changes: dict[str, float] | None = None
) -> NoveltyModel:
    """The model a run starts from: ``config.state`` loaded (any model, with its delayed
    learning if it was saved with it), else a fresh ``config.model`` of ``dim`` inputs; then
    the hyper-parameters and readout asked for, and the delay
    (:func:`~habsom.pipeline.delayed.with_delay`).

    Raises
    ------
    ParameterError
        An unknown model, a saved model that expects another number of inputs, or a delay
        the saved model does not learn with.
    """
    from habsom.models.registry import make_model, takes
    from habsom.pipeline.delayed import DelayedLearning, load_model, with_delay

    m = config.scoring
    size: dict[str, Any] = {k: v for k, v in (("rows", m.rows), ("cols", m.cols)) if v is not None}
    if m.state is not None and size:
        raise ParameterError(
            f"state={m.state}: a saved filter keeps its map size; drop `rows`/`cols`"
        )
    if size and m.state is None and not takes(m.model, "rows"):
        raise ParameterError(f"`rows`/`cols`: the {m.model!r} model has no map size")
    filt = load_model(m.state) if m.state else make_model(m.model, dim, seed=m.seed, **size)
    params: dict[str, Any] = {**m.model_params, **(changes or {})}
    if m.novelty is not None:
        params["novelty"] = m.novelty
    if params and isinstance(filt, DelayedLearning):  # the wrapped model changes, not its queue
        filt.model = filt.model.with_params(**params)
    elif params:
        filt = filt.with_params(**params)
    if filt.dim != dim:
        raise InputError(f"scans have {dim} values, the filter expects {filt.dim}")
    return with_delay(filt, m.delay, m.delay_form)


def stream_model(config: ScoreConfig, dim: int) -> NoveltyModel:
    """The model of a stream: as :func:`build_model`, with the time constants converted by
    the configuration's own rate and spacing (a stream cannot measure them in advance)."""
    p = config.present
    changes = apply_time_base(p.taus(), p.time_base, rate=p.rate, spacing=p.every_m)
    return build_model(config, dim, changes)
