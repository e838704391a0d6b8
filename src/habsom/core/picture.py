"""Pictures of a model: the numbers (:class:`MapLayout`) and the pieces models draw them with.

A model with a picture (:class:`~habsom.core.protocol.HasPicture`) builds its own layout,
draws it and gives the browser view its frame. What more than one topology uses is here:
a graph of nodes projected to 2-D by PCA (the GWR, and any model of loose units, draws
that), and the two kinds of frame the browser page knows, a grid heatmap and a graph.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "GRAPH_VIEW",
    "GRID_VIEW",
    "MapLayout",
    "draw_graph",
    "finite",
    "graph_frame",
    "graph_layout",
    "grid_frame",
    "node_hits",
    "pca_2d",
]

#: The browser page's names of its two map drawings: a heatmap of a grid of units, and
#: nodes with edges in the plane (``live/view/static/app.js``).
GRID_VIEW = "som"
GRAPH_VIEW = "gwr"


@dataclass(frozen=True)
class MapLayout:
    """What a picture of a model shows.

    Attributes
    ----------
    kind : str
        The model's registry name.
    efficacy : ndarray of float64
        A grid's shape ``(rows, cols)``; a graph's: one per node, by ``ids``.
    umatrix : ndarray of float64, optional
        A grid's U-matrix, shape ``(rows, cols)``.
    positions : ndarray of float64, optional
        A graph's nodes in 2-D (PCA of the weights), shape ``(n_nodes, 2)``.
    edges : ndarray of int64, optional
        A graph's edges: rows ``(a, b)`` of indices into ``positions``.
    ids : ndarray of int64, optional
        A graph's node ids (what ``winner`` reports).
    explained : tuple of float, optional
        A graph's share of the weights' variance the two PCA axes explain.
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


def finite(a: Any) -> list[float | None]:
    """Values as JSON numbers, ``None`` where not finite."""
    return [float(v) if math.isfinite(v) else None for v in np.asarray(a, dtype=np.float64)]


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


def node_hits(ids: NDArray[np.int64], winners: NDArray[np.int64]) -> NDArray[np.int64]:
    """Times each node of ``ids`` (sorted) won among ``winners`` (others are ignored)."""
    ids = np.asarray(ids, dtype=np.int64)
    w = np.asarray(winners, dtype=np.int64)
    pos = np.searchsorted(ids, w)
    ok = (pos < ids.size) & (ids[np.minimum(pos, ids.size - 1)] == w) if ids.size else w < 0
    return np.bincount(pos[ok], minlength=ids.size).astype(np.int64)


def graph_layout(
    kind: str,
    weights: NDArray[np.float64],
    ids: NDArray[np.int64],
    edges: NDArray[np.int64],
    efficacy: NDArray[np.float64],
    winners: NDArray[np.int64] | None = None,
) -> MapLayout:
    """The layout of nodes ``ids`` (sorted) with ``weights``; ``edges``: rows whose first two
    entries are the ids of an edge's ends."""
    pos, share = pca_2d(weights)
    ids = np.asarray(ids, dtype=np.int64)
    e = np.asarray(edges, dtype=np.int64)
    index = np.stack([np.searchsorted(ids, e[:, 0]), np.searchsorted(ids, e[:, 1])], axis=1)
    return MapLayout(
        kind,
        np.asarray(efficacy, dtype=np.float64),
        positions=pos,
        edges=index.astype(np.int64),
        ids=ids,
        explained=share,
        hits=None if winners is None else node_hits(ids, winners),
    )


def grid_frame(efficacy: NDArray[np.float64]) -> dict[str, Any]:
    """A grid's frame for the browser view: its efficacy, row by row (``z``)."""
    return {"kind": GRID_VIEW, "z": [finite(row) for row in np.asarray(efficacy)]}


def graph_frame(layout: MapLayout) -> dict[str, Any]:
    """A graph's frame for the browser view: nodes in 2-D (``x``, ``y``), their efficacy
    (``c``), ids and edges (index pairs)."""
    assert layout.positions is not None and layout.edges is not None and layout.ids is not None
    return {
        "kind": GRAPH_VIEW,
        "x": finite(layout.positions[:, 0]),
        "y": finite(layout.positions[:, 1]),
        "c": finite(layout.efficacy),
        "ids": layout.ids.tolist(),
        "edges": layout.edges.tolist(),
    }


def draw_graph(plt: Any, layout: MapLayout, what: str) -> Any:
    """A figure of a graph layout: edges, nodes coloured by efficacy, sized by hits."""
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
    ax.set_title(f"{what}: {P.shape[0]} nodes, {n_e} edges; {hits_note}", fontsize=10)
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    return fig
