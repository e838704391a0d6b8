"""Pictures of a saved model: what its units learnt, how habituated each is, which have won.

Each model draws itself (:class:`~habsom.core.protocol.HasPicture`):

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
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from habsom.core.picture import MapLayout, pca_2d
from habsom.core.protocol import HasPicture
from habsom.viz.errors import FigureError

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel

__all__ = ["MapLayout", "hits", "map_layout", "pca_2d", "show_map"]


def _pictured(model: NoveltyModel) -> HasPicture:
    if not isinstance(model, HasPicture):
        raise FigureError(f"no map picture for a {model.name!r} model (it has no map_layout)")
    return model


def hits(model: NoveltyModel, winners: NDArray[np.int64]) -> NDArray[np.int64]:
    """Times each unit (a grid: shape of its map) or live node (a graph: by ``node_ids``) won."""
    h = _pictured(model).map_layout(np.asarray(winners, dtype=np.int64)).hits
    assert h is not None
    return h


def map_layout(model: NoveltyModel, *, winners: NDArray[np.int64] | None = None) -> MapLayout:
    """The numbers a picture of ``model`` shows (``winners``: of a log, for the hit counts).

    Raises
    ------
    ValueError
        A model without a picture.
    """
    return _pictured(model).map_layout(winners)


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
        A model with a picture (loaded with :func:`habsom.state.load_state`).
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

    pictured = _pictured(model)
    layout = pictured.map_layout(winners)
    plt = pyplot()
    fig = pictured.draw_map(plt, layout)
    if title:
        fig.suptitle(title)
    save_figure(fig, path)
    return layout
