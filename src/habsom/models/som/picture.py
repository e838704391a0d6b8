"""The SOM's picture: its U-matrix, each unit's efficacy and hits, on the map's grid.

Examples
--------
>>> from habsom import NoveltyFilter
>>> layout = som_layout(NoveltyFilter(16, rows=4, cols=5, seed=0))
>>> layout.kind, layout.umatrix.shape, layout.efficacy.shape
('som', (4, 5), (4, 5))
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.core.picture import MapLayout

if TYPE_CHECKING:
    from habsom.models.som.model import NoveltyFilter

__all__ = ["draw_som", "grid_hits", "som_layout", "umatrix"]


def umatrix(weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """Mean Euclidean weight distance of each unit to its 4-connected grid neighbours.

    Parameters
    ----------
    weights : ndarray of shape (rows, cols, dim)

    Examples
    --------
    >>> w = np.zeros((2, 2, 1)); w[0, 0, 0] = 3.0
    >>> umatrix(w).tolist()
    [[3.0, 1.5], [1.5, 0.0]]
    """
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 3:
        raise ValueError(f"weights of shape {w.shape}: expected (rows, cols, dim)")
    rows, cols, _ = w.shape
    total = np.zeros((rows, cols))
    count = np.zeros((rows, cols))
    dv = np.linalg.norm(w[1:] - w[:-1], axis=2)  # vertical neighbours
    total[1:] += dv
    total[:-1] += dv
    count[1:] += 1
    count[:-1] += 1
    dh = np.linalg.norm(w[:, 1:] - w[:, :-1], axis=2)
    total[:, 1:] += dh
    total[:, :-1] += dh
    count[:, 1:] += 1
    count[:, :-1] += 1
    return np.divide(total, count, out=np.zeros_like(total), where=count > 0)


def grid_hits(rows: int, cols: int, winners: NDArray[np.int64]) -> NDArray[np.int64]:
    """Times each unit of a ``rows x cols`` map won among ``winners`` (row-major indices)."""
    w = np.asarray(winners, dtype=np.int64)
    if w.size and (w.min() < 0 or w.max() >= rows * cols):
        raise ValueError(f"winners outside the map's {rows * cols} units")
    return np.bincount(w, minlength=rows * cols).reshape(rows, cols).astype(np.int64)


def som_layout(model: NoveltyFilter, winners: NDArray[np.int64] | None = None) -> MapLayout:
    """The SOM's layout: U-matrix, efficacy and (given a log's ``winners``) hits."""
    h = None if winners is None else grid_hits(model.rows, model.cols, winners)
    return MapLayout(model.name, model.efficacy, umatrix=umatrix(model.weights), hits=h)


def _grid_panel(fig: Any, ax: Any, values: NDArray[Any], label: str, cmap: str, **kw: Any) -> None:
    rows, cols = values.shape
    im = ax.imshow(values, cmap=cmap, origin="upper", interpolation="nearest", **kw)
    ax.set_xticks(range(cols))
    ax.set_yticks(range(rows))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    ax.set_title(label, fontsize=10)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)


def draw_som(plt: Any, layout: MapLayout) -> Any:
    """Three panels: the U-matrix, the efficacy and the hit counts (or where to get them)."""
    assert layout.umatrix is not None
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.3), constrained_layout=True)
    _grid_panel(fig, axes[0], layout.umatrix, "U-matrix (mean distance to neighbours)", "bone_r")
    _grid_panel(
        fig, axes[1], layout.efficacy, "efficacy y (1 = not habituated)", "viridis", vmin=0.0
    )
    if layout.hits is not None:
        _grid_panel(fig, axes[2], layout.hits, f"hits ({int(layout.hits.sum())} scans)", "magma")
        rows, cols = layout.hits.shape
        top = max(1, int(layout.hits.max()))
        for r in range(rows):
            for c in range(cols):
                n = int(layout.hits[r, c])
                if n:  # dark text on the bright end of the colour map
                    ink = "k" if n > 0.6 * top else "w"
                    axes[2].text(c, r, str(n), ha="center", va="center", fontsize=6, color=ink)
    else:
        axes[2].set_axis_off()
        axes[2].text(
            0.5,
            0.5,
            "hit counts are not in a state file:\ngive a log (habsom show-map STATE --log LOG)",
            ha="center",
            va="center",
            transform=axes[2].transAxes,
            fontsize=10,
        )
    return fig
