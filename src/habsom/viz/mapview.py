"""Pictures of a saved model: what its units learnt, how habituated each is, which have won.

- a SOM (:class:`habsom.NoveltyFilter`): the U-matrix (mean weight distance of each unit to
  its grid neighbours), each unit's efficacy, and each unit's hit count over a log;
- a GWR (:class:`habsom.models.gwr.GrowingNoveltyFilter`): its graph, nodes projected to 2-D
  by PCA of their weights, edges drawn, efficacy as colour (and hits as size, where given).

:func:`map_layout` computes the numbers (no plotting); :func:`show_map` draws them.

Examples
--------
>>> from habsom import NoveltyFilter
>>> f = NoveltyFilter(16, rows=4, cols=5, seed=0)
>>> layout = map_layout(f)
>>> layout.kind, layout.umatrix.shape, layout.efficacy.shape
('som', (4, 5), (4, 5))
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from habsom.viz.errors import FigureError

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel

__all__ = ["MapLayout", "hits", "map_layout", "pca_2d", "show_map", "umatrix"]


@dataclass(frozen=True)
class MapLayout:
    """What a picture of a model shows.

    Attributes
    ----------
    kind : {"som", "gwr"}
    efficacy : ndarray of float64
        SOM: shape ``(rows, cols)``; GWR: one per node, by ``ids``.
    umatrix : ndarray of float64, optional
        SOM: shape ``(rows, cols)``.
    positions : ndarray of float64, optional
        GWR: each node's 2-D position (PCA of the weights), shape ``(n_nodes, 2)``.
    edges : ndarray of int64, optional
        GWR: rows ``(a, b)`` of indices into ``positions``.
    ids : ndarray of int64, optional
        GWR: the nodes' ids (what ``winner`` reports).
    explained : tuple of float, optional
        GWR: share of the weights' variance the two PCA axes explain.
    hits : ndarray of int64, optional
        Times each unit or node won over a log (same shape as ``efficacy``).
    """

    kind: str
    efficacy: NDArray[np.float64]
    umatrix: NDArray[np.float64] | None = None
    positions: NDArray[np.float64] | None = None
    edges: NDArray[np.int64] | None = None
    ids: NDArray[np.int64] | None = None
    explained: tuple[float, float] | None = None
    hits: NDArray[np.int64] | None = None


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
        raise FigureError(f"weights of shape {w.shape}: expected (rows, cols, dim)")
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


def pca_2d(X: NDArray[np.float64]) -> tuple[NDArray[np.float64], tuple[float, float]]:
    """Rows of ``X`` projected on their first two principal axes, and each axis's share
    of the variance (signs fixed: each axis points to its largest coordinate).

    Examples
    --------
    >>> P, share = pca_2d(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))
    >>> P[:, 0].round(6).tolist(), round(share[0], 6)
    ([-1.0, 0.0, 1.0], 1.0)
    """
    A = np.asarray(X, dtype=np.float64)
    n = A.shape[0]
    out = np.zeros((n, 2))
    if n == 0:
        return out, (0.0, 0.0)
    C = A - A.mean(axis=0)
    _, s, vt = np.linalg.svd(C, full_matrices=False)
    k = min(2, vt.shape[0])
    for j in range(k):
        v = vt[j]
        if v[np.argmax(np.abs(v))] < 0:
            v = -v
        out[:, j] = C @ v
    var = s**2
    tot = float(var.sum())
    share = [float(var[j] / tot) if tot > 0 and j < k else 0.0 for j in range(2)]
    return out, (share[0], share[1])


def hits(model: NoveltyModel, winners: NDArray[np.int64]) -> NDArray[np.int64]:
    """Times each unit (SOM, shape of its map) or live node (GWR, by ``node_ids``) won."""
    w = np.asarray(winners, dtype=np.int64)
    if model.name == "som":
        rows, cols = model.efficacy.shape  # type: ignore[attr-defined]
        if w.size and (w.min() < 0 or w.max() >= rows * cols):
            raise FigureError(f"winners outside the map's {rows * cols} units")
        return np.bincount(w, minlength=rows * cols).reshape(rows, cols).astype(np.int64)
    ids = np.asarray(model.node_ids, dtype=np.int64)  # type: ignore[attr-defined]
    pos = np.searchsorted(ids, w)
    ok = (pos < ids.size) & (ids[np.minimum(pos, ids.size - 1)] == w) if ids.size else w < 0
    return np.bincount(pos[ok], minlength=ids.size).astype(np.int64)


def map_layout(model: NoveltyModel, *, winners: NDArray[np.int64] | None = None) -> MapLayout:
    """The numbers a picture of ``model`` shows (``winners``: of a log, for the hit counts).

    Raises
    ------
    ValueError
        A model that is neither a SOM nor a GWR.
    """
    h = None if winners is None else hits(model, winners)
    m: Any = model
    if model.name == "som":
        return MapLayout("som", m.efficacy, umatrix=umatrix(m.weights), hits=h)
    if model.name == "gwr":
        pos, share = pca_2d(m.weights)
        ids = np.asarray(m.node_ids, dtype=np.int64)
        e = np.asarray(m.edges, dtype=np.int64)
        edges = np.stack([np.searchsorted(ids, e[:, 0]), np.searchsorted(ids, e[:, 1])], axis=1)
        return MapLayout(
            "gwr",
            np.asarray(m.efficacy, dtype=np.float64),
            positions=pos,
            edges=edges.astype(np.int64),
            ids=ids,
            explained=share,
            hits=h,
        )
    raise FigureError(f"no map picture for a {model.name!r} model (som and gwr have one)")


def show_map(
    model: NoveltyModel,
    path: str | os.PathLike[str],
    *,
    winners: NDArray[np.int64] | None = None,
    title: str | None = None,
) -> MapLayout:
    """Draw ``model`` into ``path`` (PNG, SVG, PDF by its suffix), atomically.

    Parameters
    ----------
    model : NoveltyModel
        A SOM or a GWR (loaded with :func:`habsom.state.load_state`).
    path : path-like
    winners : ndarray of int64, optional
        The winners of a log scored without learning (for the hit counts); without them
        the picture says hit counts are not in a state file.
    title : str, optional

    Returns
    -------
    MapLayout
        The numbers drawn.
    """
    from habsom.viz.figures import pyplot, save_figure

    layout = map_layout(model, winners=winners)
    plt = pyplot()
    fig = _draw_som(plt, layout) if layout.kind == "som" else _draw_gwr(plt, layout)
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
    return layout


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


def _draw_som(plt: Any, layout: MapLayout) -> Any:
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


def _draw_gwr(plt: Any, layout: MapLayout) -> Any:
    from matplotlib.collections import LineCollection

    assert layout.positions is not None and layout.edges is not None
    fig, ax = plt.subplots(figsize=(7.5, 6.0), constrained_layout=True)
    P = layout.positions
    if layout.edges.size:
        segs = np.stack([P[layout.edges[:, 0]], P[layout.edges[:, 1]]], axis=1)
        ax.add_collection(LineCollection(list(segs), colors="0.6", linewidths=0.8, zorder=1))
    if layout.hits is not None:
        size = 12 + 180 * np.sqrt(layout.hits / max(1, int(layout.hits.max())))
    else:
        size = np.full(P.shape[0], 40.0)
    sc = ax.scatter(
        P[:, 0],
        P[:, 1],
        c=layout.efficacy,
        s=size,
        cmap="viridis",
        vmin=0.0,
        vmax=max(1.0, float(layout.efficacy.max(initial=1.0))),
        edgecolors="k",
        linewidths=0.4,
        zorder=2,
    )
    fig.colorbar(sc, ax=ax, label="efficacy (firing counter, 1 = not habituated)")
    a, b = layout.explained or (0.0, 0.0)
    ax.set_xlabel(f"principal axis 1 ({100 * a:.0f}% of variance)")
    ax.set_ylabel(f"principal axis 2 ({100 * b:.0f}% of variance)")
    n_e = int(layout.edges.shape[0])
    hits_note = (
        f"size: hits over {int(layout.hits.sum())} scans"
        if layout.hits is not None
        else "hit counts are not in a state file (give --log)"
    )
    ax.set_title(f"GWR: {P.shape[0]} nodes, {n_e} edges; {hits_note}", fontsize=10)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    return fig
