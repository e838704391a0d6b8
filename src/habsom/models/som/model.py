"""The habituating self-organising map novelty filter (Marsland, Nehmzow & Shapiro 2000)."""

from __future__ import annotations

import os
import threading
from dataclasses import fields, replace
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom.core._flat import Count, scan
from habsom.core.batch import BatchModel
from habsom.core.inputs import INPUT_LIMIT, as_array, bad_values_message
from habsom.core.params import Table
from habsom.core.picture import GRID_VIEW, MapLayout, grid_frame
from habsom.core.protocol import NoveltyReadout, Trace
from habsom.core.readout import (
    EFFICACY,
    Scale,
    initial_residual_state,
    range_many,
    readout_many,
    residual_arrays,
    residual_scales,
    residual_state_size,
)
from habsom.core.seeds import generator
from habsom.errors import InputError, ParameterError
from habsom.models.som import _kernels as K
from habsom.models.som import _kernels_learn as KL
from habsom.models.som import _kernels_score as KS
from habsom.models.som.codec import check_capacity, filter_from_state
from habsom.models.som.params import DEFAULT_COLS, DEFAULT_ROWS, PARAMS, FilterParams, Stimulus
from habsom.models.som.picture import draw_som, som_layout

__all__ = ["NoveltyFilter"]

_D = FilterParams()
_F64 = np.dtype(np.float64)
_BAD = float(K.BAD_INPUT)


class NoveltyFilter(BatchModel):
    """A habituating self-organising map: novelty of each input scan, learned online.

    A ``rows x cols`` Kohonen map clusters the inputs; each unit ``j`` reaches the output
    through a habituable synapse of efficacy ``y_j``; the novelty of an input is the efficacy
    of its winning unit, read before any update. One step on input ``v``:

    1. ``d_j = sum_i (w_ji - v_i)^2`` for every unit; the winner ``c = argmin_j d_j``
       (ties go to the lowest row-major index).
    2. The novelty is ``y_c`` (the paper's readout; ``novelty=`` chooses another, below).
    3. If learning: for ``j`` in ``N(c)``, the units at Chebyshev grid distance ``<= radius``
       from ``c`` (no wrap-around), ``w_j += eta (v - w_j)``; and every efficacy takes one
       Euler step of Stanley's ``tau dy/dt = alpha (y0 - y) - S``::

           y_j += (alpha (y0 - y_j) - S_j) / tau_j

       with ``(S, tau) = (1, tau_winner)`` for ``c``, ``(1, tau_neighbour)`` for the rest of
       ``N(c)`` and ``(0, tau_recover)`` for all other units, which thereby forget (recover).
       With ``forget=False`` the units outside ``N(c)`` keep their efficacy.
    4. If not learning, nothing changes: the step only reads out.

    Parameters
    ----------
    dim : int
        Length of an input vector (16 sonars in the paper).
    rows, cols : int, default=10
        Map size (the paper: 10 x 10).
    seed : int or numpy.random.Generator, optional
        Seeds the initial weights, uniform in ``[0, 1)``.
    eta : float, default=0.25
        Learning rate, ``0 <= eta <= 1``.
    eta_neighbour : float, optional
        Learning rate of the winner's neighbours; ``eta`` when omitted (the paper). Not in the
        paper: a documented extension.
    radius : int, default=1
        Neighbourhood radius (1: the winner's eight neighbours).
    alpha : float, default=1.05
        Recovery constant of the habituation.
    y0 : float, default=1.0
        Resting efficacy.
    tau_winner, tau_neighbour, tau_recover : float, default=3.33, 14.33, 100.0
        Habituation time constants in presentations; each must be ``>= alpha``.
    stimulus : {"unit", "distance"}, default="unit"
        ``"unit"``: ``S = 1`` for the winner and its neighbours (the paper's Figure 1 and the
        authors' later work). ``"distance"``: the paper's literal "the input is S(t) = d",
        read as ``S_j = d_j`` for each unit in ``N(c)``.
    novelty : {"efficacy", "mismatch", "combined", "nearer", "farther", "range", \
"range-combined"}, default="efficacy"
        The readout: ``"efficacy"`` is ``y_c`` (the paper's); ``"mismatch"`` is
        ``1 - exp(-|v - w_c| / scale)``; ``"combined"`` is ``1 - (1 - m)(1 - e)``, novel when
        unmatched *or* not yet habituated (``e``: the efficacy rescaled to ``[0, 1]``);
        ``"nearer"``, ``"farther"``, ``"range"`` and ``"range-combined"`` read the residual
        ``v - w_c`` of range inputs per input and per side (an obstacle that appears makes
        readings nearer, one that goes away farther), scaled per input. Exact definitions in
        :mod:`habsom.core.readout`.
    scale : float or "auto", default="auto"
        Distance scale of the mismatch; ``"auto"``: the ``scale_quantile`` quantile of the
        last ``scale_window`` winner distances seen while learning, recomputed every
        ``scale_refresh`` learning steps (no labels needed).
    scale_quantile, scale_window, scale_refresh : float, int, int, default=0.5, 1024, 1024
        Settings of an automatic scale (see :class:`~habsom.core.readout.ReadoutParams`).

    Attributes
    ----------
    weights : ndarray of shape (rows, cols, dim)
        A copy of the map's weights.
    efficacy : ndarray of shape (rows, cols)
        A copy of the synaptic efficacies.
    last_winner : int or None
        Row-major index of the unit that won the last :meth:`step`.
    n_learned : int
        Learning steps taken so far (non-learning steps change nothing).

    Notes
    -----
    One filter serves one thread at a time: every call that reads or changes the state holds
    the filter's lock, so calls from several threads are serialised, never interleaved. To
    score in parallel, give each thread its own :meth:`copy`.

    Every input value must be finite and within ``+-INPUT_LIMIT`` (1e150), so that no
    squared distance can overflow; other inputs are refused with an
    :class:`~habsom.errors.InputError` and change nothing.

    With the unit stimulus and the defaults every efficacy stays in
    ``[y0 - 1/alpha, y0]``, and a fully habituated unit needs 280 presentations to recover
    95% of ``y0`` (the paper's "about 280").

    References
    ----------
    Marsland, S., Nehmzow, U., Shapiro, J. (2000). A real-time novelty detector for a mobile
    robot. EUREL Advanced Robotics Systems Masterclass and Conference.

    Examples
    --------
    >>> import numpy as np
    >>> f = NoveltyFilter(16, seed=0)
    >>> scan = np.full(16, 0.5)
    >>> [round(f.step(scan), 3) for _ in range(4)]
    [1.0, 0.7, 0.494, 0.353]
    >>> round(f.step(scan, learn=False), 3)   # non-learning trials only read out
    0.257
    """

    #: Registry name of the model (see :mod:`habsom.models.registry`).
    name: ClassVar[str] = "som"
    #: Every keyword beside ``dim`` and ``seed``: the map size and :class:`FilterParams`.
    PARAMS: ClassVar[Table] = PARAMS

    n_learned = Count(
        K.H_LEARNED, "Learning steps taken so far (non-learning steps change nothing)."
    )

    def __init__(
        self,
        dim: int,
        rows: int = DEFAULT_ROWS,
        cols: int = DEFAULT_COLS,
        *,
        seed: int | np.random.Generator | None = None,
        eta: float = _D.eta,
        eta_neighbour: float | None = _D.eta_neighbour,
        radius: int = _D.radius,
        alpha: float = _D.alpha,
        y0: float = _D.y0,
        tau_winner: float = _D.tau_winner,
        tau_neighbour: float = _D.tau_neighbour,
        tau_recover: float = _D.tau_recover,
        stimulus: Stimulus = _D.stimulus,
        novelty: NoveltyReadout = _D.novelty,
        scale: Scale = _D.scale,
        scale_quantile: float = _D.scale_quantile,
        scale_window: int = _D.scale_window,
        scale_refresh: int = _D.scale_refresh,
    ) -> None:
        for name, value in (("dim", dim), ("rows", rows), ("cols", cols)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ParameterError(f"{name}={value!r} must be a positive integer")
        params = FilterParams(
            eta=eta,
            eta_neighbour=eta_neighbour,
            radius=radius,
            alpha=alpha,
            y0=y0,
            tau_winner=tau_winner,
            tau_neighbour=tau_neighbour,
            tau_recover=tau_recover,
            stimulus=stimulus,
            novelty=novelty,
            scale=scale,
            scale_quantile=scale_quantile,
            scale_window=scale_window,
            scale_refresh=scale_refresh,
        )
        check_capacity(int(dim), int(rows), int(cols), params, initial=True)
        rng = generator(seed)
        w = rng.random((int(rows), int(cols), int(dim)))
        self._init_state(w, np.full((int(rows), int(cols)), params.y0), params, 0, None, None)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_weights(cls, weights: ArrayLike, **params: Any) -> NoveltyFilter:
        """A filter with explicit initial weights of shape ``(rows, cols, dim)``.

        Keyword arguments are the hyper-parameters of :class:`NoveltyFilter`; efficacies
        start at ``y0``.
        """
        w = _as_valid_array(weights, "weights", ndim=3)
        if 0 in w.shape:
            raise InputError(
                f"weights must hold at least one unit and one input, got shape {w.shape}"
            )
        p = FilterParams(**params)
        obj = cls.__new__(cls)
        obj._init_state(w, np.full(w.shape[:2], p.y0), p, 0, None, None)
        return obj

    def _init_state(
        self,
        w: NDArray[np.float64],
        y: NDArray[np.float64],
        params: FilterParams,
        n: int,
        aux: NDArray[np.float64] | None,
        rs: NDArray[np.float64] | None,
    ) -> None:
        rows, cols, dim = w.shape
        self.rows, self.cols, self.dim = int(rows), int(cols), int(dim)
        self._params = params
        self._code = params.readout.code
        units = self.rows * self.cols
        r = params.readout
        # The state: two flat arrays, of which the filter's arrays are views; the weights
        # transposed, wt[i, j] = w_ji (see habsom.models.som._kernels).
        self._fbuf, self._ibuf = K.new_state(
            self.dim, units, self.cols, r.scale_window if r.auto else 0,
            residual_state_size(r, self.dim),
        )  # fmt: skip
        self._views()
        self._rs[:] = initial_residual_state(r, self.dim) if rs is None else rs
        self._wt[:] = w.reshape(units, dim).T
        self._y[:] = y.reshape(units)
        self._p[:] = params.vector()
        if aux is not None:
            self._aux[:] = aux
        elif not r.auto:
            self._aux[K.A_SCALE] = float(r.scale)
        self.n_learned = int(n)
        self._lock = threading.Lock()
        self._kl = KL.kernels(self.dim)  # the learning kernels for this input length
        self._step = self._kl.step
        self._shape = (self.dim,)

    def _views(self) -> None:
        """The filter's arrays, as views of its two flat arrays (:func:`~habsom.models.som._kernels.views`)."""
        self._wt, self._y, self._p, self._work, self._iwork, self._aux, _ = K.views(
            self._fbuf, self._ibuf
        )
        self._rs = K.residual_state(self._fbuf, self._ibuf)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        for name in ("_lock", "_step", "_wt", "_y", "_p", "_work", "_iwork", "_aux", "_rs"):
            del state[name]  # made again from the flat arrays and the kernels
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._views()
        self._step = self._kl.step
        self._lock = threading.Lock()

    def copy(self) -> NoveltyFilter:
        """An independent copy of the filter, state included."""
        with self._lock:
            return self._copy(self._params, self._aux, self._rs)

    def _copy(
        self,
        params: FilterParams,
        aux: NDArray[np.float64] | None,
        rs: NDArray[np.float64] | None,
    ) -> NoveltyFilter:
        obj = NoveltyFilter.__new__(NoveltyFilter)
        w = self._wt.T.copy().reshape(self.rows, self.cols, self.dim)
        obj._init_state(w, self._y, params, self.n_learned, aux, rs)
        obj._iwork[0] = self._iwork[0]
        return obj

    # ------------------------------------------------------------------ state
    @property
    def params(self) -> FilterParams:
        """The hyper-parameters (frozen)."""
        return self._params

    @property
    def weights(self) -> NDArray[np.float64]:
        """A copy of the weights, shape ``(rows, cols, dim)``."""
        with self._lock:
            return self._wt.T.copy().reshape(self.rows, self.cols, self.dim)

    @property
    def efficacy(self) -> NDArray[np.float64]:
        """A copy of the synaptic efficacies, shape ``(rows, cols)``."""
        with self._lock:
            return self._y.reshape(self.rows, self.cols).copy()

    @property
    def last_winner(self) -> int | None:
        """Row-major index of the last step's winner, ``None`` before any step."""
        c = int(self._iwork[0])
        return None if c < 0 else c

    @property
    def last_distance(self) -> float | None:
        """Euclidean distance ``|v - w_c|`` of the last step's input to its winner."""
        return None if self._iwork[0] < 0 else float(self._aux[K.A_DELTA])

    @property
    def last_efficacy(self) -> float | None:
        """The efficacy ``y_c`` of the last step's winner, before the update."""
        return None if self._iwork[0] < 0 else float(self._aux[K.A_EFFICACY])

    @property
    def scale(self) -> float | None:
        """The mismatch's distance scale now: fixed, or learned (``None`` until the first
        learning step of an automatic scale)."""
        s = float(self._aux[K.A_SCALE])
        return None if s != s else s

    @property
    def residual_scale(self) -> NDArray[np.float64] | None:
        """A range readout's per-input scale now (a copy; 0 until the first learning step of
        an automatic scale); ``None`` for the other readouts."""
        return residual_scales(self._rs, self.dim)

    def unit_position(self, index: int) -> tuple[int, int]:
        """``(row, col)`` of a row-major unit index."""
        if not 0 <= index < self.rows * self.cols:
            raise ValueError(f"unit index {index} outside 0..{self.rows * self.cols - 1}")
        return divmod(int(index), self.cols)

    def reset_habituation(self) -> None:
        """Set every efficacy back to ``y0`` (keep the weights): a fully rested filter."""
        with self._lock:
            self._y[:] = self._params.y0

    def reset_efficacy(self) -> None:
        """Alias of :meth:`reset_habituation`."""
        self.reset_habituation()

    # ------------------------------------------------------------------ scoring
    def step(self, x: ArrayLike, *, learn: bool = True, forget: bool = True) -> float:
        """Present one scan; return its novelty (read before any update).

        Parameters
        ----------
        x : array_like of float, shape (dim,)
        learn : bool, default=True
            Update weights and efficacies (a learning trial); ``False`` only reads out.
        forget : bool, default=True
            While learning, let units outside the winner's neighbourhood recover.

        Raises
        ------
        InputError
            Wrong shape, non-numeric, NaN, infinite or beyond ``+-INPUT_LIMIT``; the state
            is unchanged.
        """
        if type(x) is not np.ndarray or x.dtype is not _F64 or x.shape != self._shape:
            x = scan(x, self._shape)  # anything but a float64 array of the right shape
        with self._lock:
            out: float = self._step(self._fbuf, self._ibuf, x, bool(learn), bool(forget))
            if out == _BAD and K.first_invalid(x, INPUT_LIMIT) >= 0:
                raise InputError(bad_values_message(x, "scan"))
        return out  # the kernel counted a learning step in n_learned

    def score(self, X: ArrayLike) -> NDArray[np.float64]:
        """Novelty of each row of ``X`` without any update: the filter is unchanged."""
        return self._batch(X, learn=False, forget=False, measure=False).novelty

    def _batch(self, X: ArrayLike, *, learn: bool, forget: bool, measure: bool) -> Trace:
        # Without learning, the scoring threads check the values, each its own rows.
        A = self.check_batch(X) if learn else self._batch_of_shape(X)
        n = A.shape[0]
        winners = np.empty(n, dtype=np.int64)
        eff = np.empty(n)
        with self._lock:
            if n and learn:
                novelty = np.empty(n)
                delta = np.empty(n)
                self._kl.process(
                    self._fbuf, self._ibuf, A, bool(forget), novelty, winners, delta, eff
                )
                self.n_learned += n
                return Trace(novelty=novelty, winners=winners, distance=delta, efficacy=eff)
            if not n:
                return Trace(
                    novelty=np.empty(0), winners=winners, distance=np.empty(0), efficacy=eff
                )
            sqd = np.empty(n)
            code = self._code
            ranged = self._params.readout.ranged
            distances = measure or (code != EFFICACY and not ranged)
            bad, filled = KS.winners(
                self._wt, self._y, A, winners, sqd, eff, limit=INPUT_LIMIT, distances=distances
            )
            if bad >= 0:
                raise InputError(bad_values_message(A, "batch"))
            if ranged:
                novelty = np.empty(n)
                y0, floor = self._params.y0, self._p[K.P_FLOOR]
                range_many(code, A, self._wt, winners, eff, y0, floor, self._rs, novelty)
            if distances:
                delta = sqd
                if filled:
                    np.sqrt(sqd, out=delta)
                else:
                    K.winner_distances(self._wt, A, winners, delta)
                if not ranged:
                    novelty = np.empty(n)
                    readout_many(
                        code,
                        delta,
                        eff,
                        self._params.y0,
                        self._p[K.P_FLOOR],
                        self._aux[K.A_SCALE],
                        novelty,
                    )
                self._aux[K.A_DELTA] = delta[-1]
            else:  # only the last row's distance is kept (the novelty: efficacy or range)
                if not ranged:
                    novelty = eff
                delta = np.broadcast_to(np.nan, (n,))
                last = sqd[-1:]
                K.winner_distances(self._wt, A[-1:], winners[-1:], last)
                self._aux[K.A_DELTA] = last[0]
            self._iwork[0] = winners[-1]
            self._aux[K.A_EFFICACY] = eff[-1]
        return Trace(novelty=novelty, winners=winners, distance=delta, efficacy=eff)

    def check_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` as a contiguous float64 array of shape ``(n, dim)``, or an :class:`InputError`."""
        A = _as_valid_array(X, "batch", ndim=2)
        if A.shape[1] != self.dim:
            raise InputError(f"batch must have {self.dim} columns, got shape {A.shape}")
        return A

    def _batch_of_shape(self, X: ArrayLike) -> NDArray[np.float64]:
        """As :meth:`check_batch`, but the values are left for the caller to check."""
        A = as_array(X, "batch", ndim=2)
        if A.shape[1] != self.dim:
            raise InputError(f"batch must have {self.dim} columns, got shape {A.shape}")
        return A

    def winners(self, X: ArrayLike) -> NDArray[np.int64]:
        """The winning unit of each row of ``X`` (row-major index), without any update."""
        A = self._batch_of_shape(X)
        n = A.shape[0]
        out = np.empty(n, dtype=np.int64)
        if n:
            with self._lock:
                bad, _ = KS.winners(
                    self._wt,
                    self._y,
                    A,
                    out,
                    np.empty(n),
                    np.empty(n),
                    limit=INPUT_LIMIT,
                    distances=False,
                )
            if bad >= 0:
                raise InputError(bad_values_message(A, "batch"))
        return out

    # ------------------------------------------------------------------ persistence
    def state_arrays(self) -> dict[str, NDArray[Any]]:
        """The state's arrays: ``weights``, ``efficacy``, for an automatic scale the ring of
        recent winner distances ``scale_ring`` and, for a range readout's automatic scale,
        its per-input scales ``residual_scale`` ``(dim,)`` and ring ``residual_ring``
        ``(scale_window, dim)``."""
        with self._lock:
            out: dict[str, NDArray[Any]] = {
                "weights": self._wt.T.copy().reshape(self.rows, self.cols, self.dim),
                "efficacy": self._y.reshape(self.rows, self.cols).copy(),
            }
            r = self._params.readout
            if r.auto:
                out["scale_ring"] = self._aux[K.A_RING :].copy()
            if r.auto and r.ranged:
                out.update(residual_arrays(self._rs, self.dim))
        return out

    def state_meta(self) -> dict[str, Any]:
        """The state's metadata: map size, learning count, every parameter, the scale."""
        with self._lock:
            return {
                "rows": self.rows,
                "cols": self.cols,
                "dim": self.dim,
                "n_learned": self.n_learned,
                "params": self._params.to_dict(),
                "scale": self.scale,
                "scale_count": int(self._aux[K.A_COUNT]),
                **({"residual_count": int(self._rs[0])} if self._rs.size else {}),
            }

    @classmethod
    def from_state(cls, meta: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> NoveltyFilter:
        """Rebuild a filter from :meth:`state_meta` and :meth:`state_arrays`.

        Raises
        ------
        ValueError
            Naming the first inconsistency (sizes, dtypes, values, parameters).
        """
        return filter_from_state(meta, arrays)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole state to one ``.npz`` file, atomically (see :mod:`habsom.state`)."""
        from habsom.state import save_state

        save_state(path, self)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> NoveltyFilter:
        """Read a filter written by :meth:`save`; raises :class:`~habsom.errors.StateFileError`."""
        from habsom.state import load_state

        model = load_state(path, model="som")
        assert isinstance(model, NoveltyFilter)
        return model

    def with_params(self, **changes: Any) -> NoveltyFilter:
        """A copy of this filter, state included, with some hyper-parameters changed.

        An automatic scale keeps what it has learned unless ``scale`` or ``scale_window``
        change, which start it afresh; a range readout's per-input scale likewise, and it
        starts afresh when the readout becomes a range readout.
        """
        unknown = set(changes) - {f.name for f in fields(FilterParams)}
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(sorted(unknown))}")
        params = replace(self._params, **changes)
        old, new = self._params.readout, params.readout
        keep = new.auto and old.auto and new.scale_window == old.scale_window
        keep_rs = keep and new.ranged and old.ranged
        with self._lock:
            params.check_efficacy(self._y, unit_stimulus=params.stimulus == "unit")
            return self._copy(params, self._aux if keep else None, self._rs if keep_rs else None)

    # ------------------------------------------------------------------ contract
    @classmethod
    def test_params(cls) -> list[dict[str, Any]]:
        """Small configurations the conformance suite runs (``tests/models``)."""
        return [
            {"rows": 3, "cols": 4},
            {"rows": 2, "cols": 3, "radius": 0, "novelty": "combined", "scale_window": 16,
             "scale_refresh": 4},
            {"rows": 3, "cols": 3, "stimulus": "distance", "novelty": "mismatch", "scale": 0.5,
             "eta_neighbour": 0.1, "radius": 2},
            {"rows": 2, "cols": 3, "novelty": "range-combined", "scale_window": 16,
             "scale_refresh": 4},
            {"rows": 3, "cols": 2, "novelty": "nearer", "scale": 0.25, "radius": 0},
        ]  # fmt: skip

    @property
    def radius(self) -> int:
        """The neighbourhood radius (the experiments' schedule changes it between trials)."""
        return int(self._params.radius)

    def map_layout(self, winners: NDArray[np.int64] | None = None) -> MapLayout:
        """U-matrix, efficacy and (given a log's ``winners``) hit counts, on the grid."""
        return som_layout(self, winners)

    def draw_map(self, plt: Any, layout: MapLayout) -> Any:
        """The U-matrix, efficacy and hit panels (:func:`~habsom.models.som.picture.draw_som`)."""
        return draw_som(plt, layout)

    def view_header(self) -> dict[str, Any]:
        """The map's kind and size, for the browser view."""
        return {"kind": GRID_VIEW, "rows": self.rows, "cols": self.cols}

    def view_frame(self) -> dict[str, Any]:
        """The efficacy grid, row by row, for the browser view."""
        return grid_frame(self.efficacy)

    def __repr__(self) -> str:
        p = self._params
        return (
            f"NoveltyFilter(dim={self.dim}, rows={self.rows}, cols={self.cols}, eta={p.eta}, "
            f"radius={p.radius}, tau=({p.tau_winner}, {p.tau_neighbour}, {p.tau_recover}), "
            f"novelty={p.novelty!r}, n_learned={self.n_learned})"
        )


def _as_valid_array(x: ArrayLike, what: str, *, ndim: int) -> NDArray[np.float64]:
    a = as_array(x, what, ndim=ndim)
    if a.size and K.first_invalid(a.reshape(-1), INPUT_LIMIT) >= 0:
        raise InputError(bad_values_message(a, what))
    return a
