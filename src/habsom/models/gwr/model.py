"""``GrowingNoveltyFilter``: the Grow When Required network as a novelty model."""

from __future__ import annotations

import os
import warnings
from dataclasses import replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core._flat import Count, scan
from habsom.core.batch import BatchModel
from habsom.core.inputs import INPUT_LIMIT, as_float, bad_values_message
from habsom.core.params import Table
from habsom.core.picture import GRAPH_VIEW, MapLayout, draw_graph, graph_frame, graph_layout
from habsom.core.protocol import Trace
from habsom.core.readout import (
    ST_COUNT,
    ST_SCALE,
    ReadoutParams,
    initial_residual_state,
    residual_arrays,
    residual_scales,
    residual_state_size,
)
from habsom.core.seeds import generator
from habsom.errors import InputError, ParameterError
from habsom.models.gwr import _kernels as K
from habsom.models.gwr.codec import check_capacity
from habsom.models.gwr.params import PARAMS, GWRParams

__all__ = ["CapacityWarning", "GrowingNoveltyFilter"]


_F64 = np.dtype(np.float64)
#: The attributes that are views of the flat arrays (made again when a network is unpickled).
_VIEWS = (
    "_wt",
    "_h",
    "_age",
    "_deg",
    "_cnt",
    "_p",
    "_buf",
    "_prev",
    "_st",
    "_ring",
    "_work",
    "_iwork",
    "_rs",
)


class CapacityWarning(UserWarning):
    """Every node slot is taken: insertions are refused (and counted) from now on."""


class GrowingNoveltyFilter(BatchModel):
    """A Grow When Required network (Marsland, Shapiro & Nehmzow 2002) as a novelty filter.

    Nodes are added where the inputs need them: when the best node ``s`` matches an input
    badly (activity ``exp(-|x - w_s|) < a_T``) although it has fired often (firing counter
    ``h_s < h_T``), a new node joins half-way between ``w_s`` and the input. Each node's
    firing counter habituates as the habituating SOM's synapses do, so the novelty readouts
    of :mod:`habsom.core.protocol` apply unchanged. The full algorithm, with every order of
    operations and tie-break, is in ``docs/gwr.md``.

    Parameters
    ----------
    dim : int
        Length of an input vector.
    seed : int or numpy.random.Generator, optional
        Seeds the two initial nodes' weights, uniform in ``[0, 1)``.
    **params
        The hyper-parameters of :class:`~habsom.models.gwr.params.GWRParams`
        (``activity_threshold``, ``firing_threshold``, ``eps_winner``, ``eps_neighbour``,
        ``alpha``, ``y0``, ``tau_winner``, ``tau_neighbour``, ``tau_recover``, ``max_age``,
        ``max_nodes``, ``calibration_window``, ``novelty``, ``scale``).

    Attributes
    ----------
    n_nodes : int
        Nodes alive.
    n_learned : int
        Learning steps taken.
    insertions_refused : int
        Insertions the network wanted while every slot was taken (a
        :class:`CapacityWarning` is issued the first time).

    References
    ----------
    Marsland, S., Shapiro, J., Nehmzow, U. (2002). A self-organising network that grows when
    required. Neural Networks 15(8-9), 1041-1058.

    Examples
    --------
    >>> import numpy as np
    >>> g = GrowingNoveltyFilter(4, seed=0)
    >>> X = np.random.default_rng(1).random((500, 4))
    >>> nov = g.process(X)
    >>> g.n_nodes > 2, bool(nov[-50:].mean() < nov[:50].mean())
    (True, True)
    """

    name: ClassVar[str] = "gwr"
    #: Every keyword beside ``dim`` and ``seed``: those of :class:`GWRParams`.
    PARAMS: ClassVar[Table] = PARAMS

    n_learned = Count(K.H_LEARNED, "Learning steps taken.")

    def __init__(
        self,
        dim: int,
        *,
        seed: int | np.random.Generator | None = None,
        **params: Any,
    ) -> None:
        if isinstance(dim, bool) or not isinstance(dim, (int, np.integer)) or dim < 1:
            raise ValueError(f"dim={dim!r} must be a positive integer")
        p = GWRParams(**params)
        rng = generator(seed)
        self._allocate(int(dim), p)
        self._wt[:, :2] = rng.random((2, int(dim))).T
        self._alive[:2] = True
        self._cnt[K.C_HI] = 2
        self._cnt[K.C_ALIVE] = 2

    # ------------------------------------------------------------------ construction
    def _allocate(self, dim: int, params: GWRParams) -> None:
        check_capacity(dim, params)
        M = params.max_nodes
        self.dim = dim
        self._params = params
        ring, st = params.readout.initial_state()
        # The state: two flat arrays and ``alive``, of which the network's arrays are views.
        self._fbuf, self._ibuf = K.new_state(
            dim,
            M,
            max(params.calibration_window - 1, 1),
            ring.size,
            residual_state_size(params.readout, dim),
        )
        self._alive = np.zeros(M, dtype=np.bool_)
        self._views()
        self._rs[:] = initial_residual_state(params.readout, dim)
        self._p[:] = params.vector()
        self._st[:] = st
        self._h[:] = params.y0
        self._age[:] = -1
        self._work[M : 2 * M] = 1.0
        self._iwork[M + 2] = -1  # no winner yet
        self.n_learned = 0
        self._warned = False
        self._step = K.step
        self._shape = (dim,)

    def _views(self) -> None:
        """The network's arrays, as views of its flat arrays (:func:`~habsom.models.gwr._kernels.views`)."""
        state, self._work, self._iwork, _ = K.views(self._fbuf, self._ibuf, self._alive)
        (
            self._wt,
            self._h,
            _,
            self._age,
            self._deg,
            self._cnt,
            self._p,
            self._buf,
            self._prev,
            self._st,
            self._ring,
        ) = state
        self._rs = K.residual_state(self._fbuf, self._ibuf)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for name in (*_VIEWS, "_step"):
            del state[name]  # made again from the flat arrays and the kernels' module
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._views()
        self._step = K.step

    @property
    def params(self) -> GWRParams:
        """The hyper-parameters (frozen)."""
        return self._params

    def copy(self) -> GrowingNoveltyFilter:
        """An independent copy, state included."""
        return GrowingNoveltyFilter.from_state(self.state_meta(), self.state_arrays())

    def with_params(self, **changes: Any) -> GrowingNoveltyFilter:
        """A copy, state included, with some hyper-parameters changed (``max_nodes`` no
        lower than the slots in use).

        A calibrated ``a_T`` and a learned scale are kept while their settings stay; a fixed
        ``a_T`` or a new ``calibration_window`` starts the calibration again, and a new
        ``scale_window`` the automatic scale.
        """
        unknown = set(changes) - {p.name for p in PARAMS}
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(sorted(unknown))}")
        old = self._params
        params = replace(old, **changes)
        used = int(self._cnt[K.C_HI])
        if params.max_nodes < used:
            raise ParameterError(
                f"max_nodes={params.max_nodes!r} must be at least the {used} node slots in use"
            )
        meta, arrays = self.state_meta(), self.state_arrays()
        meta["params"] = params.to_dict()
        if not params.calibrates or params.calibration_window != old.calibration_window:
            meta["calibration_seen"] = 0
            arrays["calibration"] = np.zeros(max(params.calibration_window - 1, 1) + self.dim)
        new_r, old_r = params.readout, old.readout
        if not new_r.auto:
            arrays.pop("scale_ring", None)
        elif not (old_r.auto and new_r.scale_window == old_r.scale_window):
            arrays["scale_ring"] = np.zeros(new_r.scale_window)
            meta["scale_count"] = 0
        _residual_for(new_r, old_r, self.dim, meta, arrays)
        return GrowingNoveltyFilter.from_state(meta, arrays)

    # ------------------------------------------------------------------ state
    @property
    def n_nodes(self) -> int:
        """Nodes alive."""
        return int(self._cnt[K.C_ALIVE])

    @property
    def insertions(self) -> int:
        """Nodes inserted so far."""
        return int(self._cnt[K.C_INSERTED])

    @property
    def removals(self) -> int:
        """Nodes removed (left without edges) so far."""
        return int(self._cnt[K.C_REMOVED])

    @property
    def insertions_refused(self) -> int:
        """Insertions refused because every one of ``max_nodes`` slots was taken."""
        return int(self._cnt[K.C_REFUSED])

    @property
    def at_capacity(self) -> bool:
        """Whether every slot holds a node."""
        return self.n_nodes == self._params.max_nodes

    @property
    def node_ids(self) -> NDArray[np.int64]:
        """Ids of the live nodes, ascending (a node keeps its id for its life)."""
        return np.flatnonzero(self._alive).astype(np.int64)

    @property
    def weights(self) -> NDArray[np.float64]:
        """A copy of the live nodes' weights, shape ``(n_nodes, dim)``, rows by :attr:`node_ids`."""
        return self._wt[:, self._alive].T.copy()

    @property
    def efficacy(self) -> NDArray[np.float64]:
        """A copy of the live nodes' firing counters, by :attr:`node_ids`."""
        return self._h[self._alive].copy()

    @property
    def edges(self) -> NDArray[np.int64]:
        """Every edge once, as rows ``(i, j, age)`` with ``i < j``, sorted."""
        i, j = np.nonzero(np.triu(self._age >= 0, 1))
        return np.stack([i, j, self._age[i, j]], axis=1).astype(np.int64)

    @property
    def activity_threshold(self) -> float | None:
        """``a_T`` in use; ``None`` while ``"auto"`` is still calibrating."""
        if self._params.activity_threshold == "auto" and not self.calibrated:
            return None
        return float(self._p[K.P_AT])

    @property
    def scale(self) -> float | None:
        """The mismatch's distance scale now: fixed, or learned (``None`` until the first
        learning step of an automatic scale)."""
        s = float(self._st[ST_SCALE])
        return None if s != s else s

    @property
    def residual_scale(self) -> NDArray[np.float64] | None:
        """A range readout's per-input scale now (a copy; 0 until the first learning step of
        an automatic scale); ``None`` for the other readouts."""
        return residual_scales(self._rs, self.dim)

    @property
    def calibrated(self) -> bool:
        """Whether an ``"auto"`` ``activity_threshold`` has been set from the data."""
        return int(self._cnt[K.C_SEEN]) >= int(self._p[K.P_WINDOW])

    @property
    def last_winner(self) -> int | None:
        """Id of the last scan's best node, ``None`` before any scan."""
        s = int(self._iwork[self._params.max_nodes + 2])
        return None if s < 0 else s

    @property
    def last_distance(self) -> float | None:
        """``|x - w_s|`` of the last scan and its best node, ``None`` before any scan."""
        M = self._params.max_nodes
        return None if self._iwork[M + 2] < 0 else float(self._work[3 * M + 2])

    @property
    def last_efficacy(self) -> float | None:
        """The firing counter ``h_s`` of the last step's best node, before the update."""
        M = self._params.max_nodes
        return None if self._iwork[M + 2] < 0 else float(self._work[3 * M + 3])

    def reset_habituation(self) -> None:
        """Every firing counter back to ``y0`` (weights and edges kept)."""
        self._h[:] = self._params.y0

    # ------------------------------------------------------------------ scoring
    def step(self, x: ArrayLike, *, learn: bool = True, forget: bool = True) -> float:
        """Present one scan; return its novelty, read before any update.

        Parameters
        ----------
        x : array_like of float, shape (dim,)
        learn : bool, default=True
            Grow, adapt and habituate; ``False`` only reads out (nothing changes).
        forget : bool, default=True
            While learning, nodes other than the winner and its neighbours recover towards
            ``y0`` with ``tau_recover`` (not in the 2002 paper: pass ``False`` for it).

        Raises
        ------
        InputError
            Wrong shape, non-numeric, NaN or infinite values; the state is unchanged.
        """
        if type(x) is not np.ndarray or x.dtype is not _F64 or x.shape != self._shape:
            x = scan(x, self._shape)  # anything but a float64 array of the right shape
        refused = -1 if self._warned else self._cnt[K.C_REFUSED]
        out: float = self._step(self._fbuf, self._ibuf, self._alive, x, bool(learn), bool(forget))
        if out == K.BAD_INPUT and not (np.abs(x) <= INPUT_LIMIT).all():
            raise InputError(bad_values_message(x, "scan"))
        if refused >= 0 and learn and self._cnt[K.C_REFUSED] != refused:
            self._capacity_warning()
        return out  # the kernel counted a learning step in n_learned

    def _batch(self, X: ArrayLike, *, learn: bool, forget: bool, measure: bool) -> Trace:
        # The kernel measures each scan's winner, distance and firing counter either way.
        A = self.check_batch(X)
        n = A.shape[0]
        tr = Trace(np.empty(n), np.empty(n, dtype=np.int64), np.empty(n), np.empty(n))
        if n:
            refused = self._cnt[K.C_REFUSED]
            K.process(
                self._fbuf,
                self._ibuf,
                self._alive,
                A,
                bool(learn),
                bool(forget),
                tr.novelty,
                tr.winners,
                tr.distance,
                tr.efficacy,
            )
            self._work[3 * self._params.max_nodes + 3] = tr.efficacy[-1]  # as a step leaves it
            if learn:
                self.n_learned += n
                if self._cnt[K.C_REFUSED] != refused:
                    self._capacity_warning()
        return tr

    def score(self, X: ArrayLike) -> NDArray[np.float64]:
        """Novelty of each row without any update (the model is unchanged)."""
        M = self._params.max_nodes
        last = self._iwork[M + 2], self._work[3 * M + 2]
        out = self.trace(X, learn=False).novelty
        self._iwork[M + 2], self._work[3 * M + 2] = last
        return out

    def check_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` as a contiguous float64 array of shape ``(n, dim)``, or an :class:`InputError`."""
        A = as_float(X, "batch")
        if A.ndim != 2:
            raise InputError(f"batch must be 2-d, got {A.ndim}-d array of shape {A.shape}")
        if A.shape[1] != self.dim:
            raise InputError(f"batch must have {self.dim} columns, got shape {A.shape}")
        if not (np.abs(A) <= INPUT_LIMIT).all():
            raise InputError(bad_values_message(A, "batch"))
        return np.ascontiguousarray(A)

    def _capacity_warning(self) -> None:
        if not self._warned:
            self._warned = True
            warnings.warn(
                f"GrowingNoveltyFilter is full ({self._params.max_nodes} nodes): insertions "
                "are refused from now on (counted in insertions_refused); raise max_nodes",
                CapacityWarning,
                stacklevel=3,
            )

    # ------------------------------------------------------------------ persistence
    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """The state's arrays: live nodes' ids, weights and counters, the edge list, the
        a_T calibration buffer, for an automatic scale the ring of recent winner distances
        ``scale_ring`` and, for a range readout's automatic scale, its per-input scales
        ``residual_scale`` and ring ``residual_ring`` ``(scale_window, dim)`` (copies)."""
        out = {
            "node_ids": self.node_ids,
            "weights": self.weights,
            "efficacy": self.efficacy,
            "edges": self.edges,
            "calibration": np.concatenate([self._buf, self._prev]),
        }
        r = self._params.readout
        if r.auto:
            out["scale_ring"] = self._ring.copy()
        if r.auto and r.ranged:
            out.update(residual_arrays(self._rs, self.dim))
        return out

    def state_meta(self) -> dict[str, Any]:
        """Sizes, parameters, calibrated values and counters (JSON-able)."""
        return {
            "dim": self.dim,
            "params": self._params.to_dict(),
            "n_learned": self.n_learned,
            "slots_used": int(self._cnt[K.C_HI]),
            "insertions": self.insertions,
            "removals": self.removals,
            "insertions_refused": self.insertions_refused,
            "calibration_seen": int(self._cnt[K.C_SEEN]),
            "activity_threshold_value": float(self._p[K.P_AT]),
            "scale": self.scale,
            "scale_count": int(self._st[ST_COUNT]),
            **({"residual_count": int(self._rs[0])} if self._rs.size else {}),
        }

    @classmethod
    def from_state(
        cls, meta: dict[str, Any], arrays: dict[str, NDArray[Any]]
    ) -> GrowingNoveltyFilter:
        """Rebuild a network from :meth:`state_meta` and :meth:`state_arrays`.

        Raises ``ValueError`` naming the first inconsistency (sizes, ids, edges, values).
        """
        from habsom.models.gwr.codec import decode

        return decode(cls, meta, arrays)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole state to one file, atomically (see :mod:`habsom.state`)."""
        from habsom.state import save_state

        save_state(path, self)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GrowingNoveltyFilter:
        """Read a network written by :meth:`save`; raises :class:`~habsom.errors.StateFileError`."""
        from habsom.state import load_state

        model = load_state(path)
        if not isinstance(model, GrowingNoveltyFilter):
            raise InputError(f"{path}: holds a {type(model).__name__}, not a GWR network")
        return model

    # ------------------------------------------------------------------ contract
    @classmethod
    def test_params(cls) -> list[dict[str, Any]]:
        """Small configurations the conformance suite runs (``tests/models``): one that
        fills its slots, one calibrating ``a_T``, one with a fixed scale."""
        return [
            {"max_nodes": 12},
            {"max_nodes": 8, "activity_threshold": "auto", "calibration_window": 5,
             "novelty": "combined", "scale_window": 16, "scale_refresh": 4},
            {"max_nodes": 6, "activity_threshold": 1.0, "firing_threshold": 1.5,
             "novelty": "mismatch", "scale": 0.5, "max_age": 3},
            {"max_nodes": 10, "novelty": "range", "scale_window": 16, "scale_refresh": 4},
            {"max_nodes": 6, "novelty": "farther", "scale": 0.25},
        ]  # fmt: skip

    def map_layout(self, winners: NDArray[np.int64] | None = None) -> MapLayout:
        """The graph: nodes projected to 2-D by PCA of their weights, edges, efficacy and
        (given a log's ``winners``) hit counts."""
        return graph_layout(
            self.name, self.weights, self.node_ids, self.edges, self.efficacy, winners
        )

    def draw_map(self, plt: Any, layout: MapLayout) -> Any:
        """The graph, coloured by efficacy and sized by hits."""
        return draw_graph(plt, layout, "GWR")

    def view_header(self) -> dict[str, Any]:
        """The map's kind, for the browser view."""
        return {"kind": GRAPH_VIEW}

    def view_frame(self) -> dict[str, Any]:
        """The graph now, for the browser view."""
        return graph_frame(self.map_layout())

    def __repr__(self) -> str:
        p = self._params
        return (
            f"GrowingNoveltyFilter(dim={self.dim}, n_nodes={self.n_nodes}, "
            f"max_nodes={p.max_nodes}, novelty={p.novelty!r}, n_learned={self.n_learned})"
        )


def _residual_for(
    new: ReadoutParams,
    old: ReadoutParams,
    dim: int,
    meta: dict[str, Any],
    arrays: dict[str, NDArray[Any]],
) -> None:
    """A state's per-input scale for the readout ``new`` (``old``: the readout it was learned
    with): kept while both are range readouts with the same automatic scale, else fresh, and
    none for the other readouts."""
    keep = new.auto and old.auto and new.ranged and old.ranged
    if not (new.auto and new.ranged):
        arrays.pop("residual_scale", None)
        arrays.pop("residual_ring", None)
        meta.pop("residual_count", None)
    elif not (keep and new.scale_window == old.scale_window):
        arrays["residual_scale"] = np.zeros(dim)
        arrays["residual_ring"] = np.zeros((new.scale_window, dim))
        meta["residual_count"] = 0
