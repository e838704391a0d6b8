"""The habituating self-organising map novelty filter (Marsland, Nehmzow & Shapiro 2000)."""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from habsom import _kernels as K
from habsom import _kernels_learn as KL
from habsom._blas import blas_threads
from habsom.errors import InputError
from habsom.habituation import check_time_constant

__all__ = ["FilterParams", "NoveltyFilter"]

Stimulus = Literal["unit", "distance"]

# Rows scored per matrix product when not learning (bounds the temporary distance matrix).
_CHUNK = 1024
_EPS = float(np.finfo(np.float64).eps)


@dataclass(frozen=True)
class FilterParams:
    """The filter's hyper-parameters, defaults from the paper. See :class:`NoveltyFilter`."""

    eta: float = 0.25
    eta_neighbour: float | None = None
    radius: int = 1
    alpha: float = 1.05
    y0: float = 1.0
    tau_winner: float = 3.33
    tau_neighbour: float = 14.33
    tau_recover: float = 100.0
    stimulus: Stimulus = "unit"

    def __post_init__(self) -> None:
        for name in ("eta", "alpha", "y0", "tau_winner", "tau_neighbour", "tau_recover"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name}={value!r} must be a number")
            if not math.isfinite(value):
                raise ValueError(f"{name}={value!r} must be finite")
        for name in ("eta", "eta_neighbour"):
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name}={value!r} must be a number")
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name}={value!r} must lie in [0, 1] (the paper: 0 <= eta <= 1)")
        if isinstance(self.radius, bool) or not isinstance(self.radius, (int, np.integer)):
            raise ValueError(f"radius={self.radius!r} must be an integer number of grid units")
        if self.radius < 0:
            raise ValueError(f"radius={self.radius!r} must be >= 0")
        if self.y0 <= 0:
            raise ValueError(f"y0={self.y0!r} must be positive")
        for name in ("tau_winner", "tau_neighbour", "tau_recover"):
            check_time_constant(name, getattr(self, name), self.alpha)
        if self.stimulus not in ("unit", "distance"):
            raise ValueError(f"stimulus={self.stimulus!r} must be 'unit' or 'distance'")

    def vector(self) -> NDArray[np.float64]:
        """The packed parameter vector the kernels read."""
        p = np.zeros(K.N_PARAMS)
        p[K.P_ETA] = self.eta
        p[K.P_ETA_NB] = self.eta if self.eta_neighbour is None else self.eta_neighbour
        p[K.P_ALPHA] = self.alpha
        p[K.P_Y0] = self.y0
        p[K.P_TAU_WINNER] = self.tau_winner
        p[K.P_TAU_NEIGHBOUR] = self.tau_neighbour
        p[K.P_TAU_RECOVER] = self.tau_recover
        p[K.P_RADIUS] = self.radius
        p[K.P_STIMULUS] = 1.0 if self.stimulus == "distance" else 0.0
        return p

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class NoveltyFilter:
    """A habituating self-organising map: novelty of each input scan, learned online.

    A ``rows x cols`` Kohonen map clusters the inputs; each unit ``j`` reaches the output
    through a habituable synapse of efficacy ``y_j``; the novelty of an input is the efficacy
    of its winning unit, read before any update. One step on input ``v``:

    1. ``d_j = sum_i (w_ji - v_i)^2`` for every unit; the winner ``c = argmin_j d_j``
       (ties go to the lowest row-major index).
    2. The novelty is ``y_c``.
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

    def __init__(
        self,
        dim: int,
        rows: int = 10,
        cols: int = 10,
        *,
        seed: int | np.random.Generator | None = None,
        eta: float = 0.25,
        eta_neighbour: float | None = None,
        radius: int = 1,
        alpha: float = 1.05,
        y0: float = 1.0,
        tau_winner: float = 3.33,
        tau_neighbour: float = 14.33,
        tau_recover: float = 100.0,
        stimulus: Stimulus = "unit",
    ) -> None:
        for name, value in (("dim", dim), ("rows", rows), ("cols", cols)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name}={value!r} must be a positive integer")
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
        )
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        w = rng.random((int(rows), int(cols), int(dim)))
        self._init_state(w, np.full((int(rows), int(cols)), params.y0), params, 0)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_weights(cls, weights: ArrayLike, **params: Any) -> NoveltyFilter:
        """A filter with explicit initial weights of shape ``(rows, cols, dim)``.

        Keyword arguments are the hyper-parameters of :class:`NoveltyFilter`; efficacies
        start at ``y0``.
        """
        w = _as_finite_array(weights, "weights", ndim=3)
        p = FilterParams(**params)
        obj = cls.__new__(cls)
        obj._init_state(w, np.full(w.shape[:2], p.y0), p, 0)
        return obj

    @classmethod
    def _from_state(
        cls,
        weights: NDArray[np.float64],
        efficacy: NDArray[np.float64],
        params: FilterParams,
        n: int,
    ) -> NoveltyFilter:
        obj = cls.__new__(cls)
        obj._init_state(weights, efficacy, params, n)
        return obj

    def _init_state(
        self, w: NDArray[np.float64], y: NDArray[np.float64], params: FilterParams, n: int
    ) -> None:
        rows, cols, dim = w.shape
        self.rows, self.cols, self.dim = int(rows), int(cols), int(dim)
        self._params = params
        # Transposed, contiguous storage: wt[i, j] = w_ji (see habsom._kernels), in one flat
        # buffer with the parameters and the efficacies (see habsom._kernels_learn.State).
        st = KL.State(w.reshape(rows * cols, dim).T, y.reshape(rows * cols), params.vector(), cols)
        self._st, self._kl = st, KL.kernels(self.dim)  # None: no kernels for this length
        self._p, self._wt, self._y, self._d, self._winner = st.p, st.wt, st.y, st.d, st.winner
        self.n_learned = int(n)

    def copy(self) -> NoveltyFilter:
        """An independent copy of the filter, state included."""
        return NoveltyFilter._from_state(self.weights, self.efficacy, self._params, self.n_learned)

    # ------------------------------------------------------------------ state
    @property
    def params(self) -> FilterParams:
        """The hyper-parameters (frozen)."""
        return self._params

    @property
    def weights(self) -> NDArray[np.float64]:
        """A copy of the weights, shape ``(rows, cols, dim)``."""
        return self._wt.T.copy().reshape(self.rows, self.cols, self.dim)

    @property
    def efficacy(self) -> NDArray[np.float64]:
        """A copy of the synaptic efficacies, shape ``(rows, cols)``."""
        return self._y.reshape(self.rows, self.cols).copy()

    @property
    def last_winner(self) -> int | None:
        """Row-major index of the last step's winner, ``None`` before any step."""
        c = int(self._winner[0])
        return None if c < 0 else c

    def unit_position(self, index: int) -> tuple[int, int]:
        """``(row, col)`` of a row-major unit index."""
        if not 0 <= index < self.rows * self.cols:
            raise ValueError(f"unit index {index} outside 0..{self.rows * self.cols - 1}")
        return divmod(int(index), self.cols)

    def reset_efficacy(self) -> None:
        """Set every efficacy back to ``y0`` (keep the weights): a fully rested filter."""
        self._y[:] = self._params.y0

    # ------------------------------------------------------------------ scoring
    def step(self, x: ArrayLike, *, learn: bool = True, forget: bool = True) -> float:
        """Present one scan; return its novelty (the winner's efficacy before any update).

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
            Wrong shape, non-numeric, NaN or infinite values; the state is unchanged.
        """
        v = x if type(x) is np.ndarray and x.dtype == np.float64 else _as_float(x, "scan")
        if v.shape != (self.dim,):
            raise InputError(f"scan must have shape ({self.dim},), got {v.shape}")
        if not v.flags.c_contiguous:
            v = np.ascontiguousarray(v)
        if self._kl is not None:
            out = self._kl.step(self._st.f, self._st.i, v, bool(learn), bool(forget))
        else:
            out = K.step(
                self._wt,
                self._y,
                v,
                self.cols,
                self._p,
                bool(learn),
                bool(forget),
                self._d,
                self._winner,
            )
        if out == K.BAD_INPUT and not np.isfinite(v).all():
            raise InputError(
                f"scan holds NaN or infinite values at {np.flatnonzero(~np.isfinite(v)).tolist()}"
            )
        if learn:
            self.n_learned += 1
        return float(out)

    def process(
        self,
        X: ArrayLike,
        *,
        learn: bool = True,
        forget: bool = True,
        return_winners: bool = False,
    ) -> Any:
        """Present a whole log of scans in order; the same numbers as :meth:`step` row by row.

        Parameters
        ----------
        X : array_like of float, shape (n_scans, dim)
        learn, forget : bool, default=True
            As in :meth:`step`, for every row.
        return_winners : bool, default=False
            Also return each row's winning unit (row-major index).

        Returns
        -------
        novelty : ndarray of float64, shape (n_scans,)
        winners : ndarray of int64, shape (n_scans,)
            Only with ``return_winners=True``.

        Raises
        ------
        InputError
            If any row is malformed; the whole batch is refused before any state changes.
        """
        A = self.check_batch(X)
        n = A.shape[0]
        novelty = np.empty(n)
        winners = np.empty(n, dtype=np.int64)
        if n:
            if learn and self._kl is not None:
                kl_args = (self._wt, self._y, A, self.cols, self._p, bool(forget))
                self._kl.process(*kl_args, novelty, winners, *self._st.scratch)
            elif learn:
                K.process_learning(
                    self._wt, self._y, A, self.cols, self._p, bool(forget), novelty, winners
                )
            else:
                self._winners_readonly(A, winners)
                novelty[:] = self._y[winners]
            self._winner[0] = winners[-1]
            if learn:
                self.n_learned += n
        return (novelty, winners) if return_winners else novelty

    def check_batch(self, X: ArrayLike) -> NDArray[np.float64]:
        """``X`` as a contiguous float64 array of shape ``(n, dim)``, or an :class:`InputError`."""
        A = _as_finite_array(X, "batch", ndim=2)
        if A.shape[1] != self.dim:
            raise InputError(f"batch must have {self.dim} columns, got shape {A.shape}")
        return A

    def winners(self, X: ArrayLike) -> NDArray[np.int64]:
        """The winning unit of each row of ``X`` (row-major index), without any update."""
        A = self.check_batch(X)
        out = np.empty(A.shape[0], dtype=np.int64)
        if A.shape[0]:
            self._winners_readonly(A, out)
        return out

    def _winners_readonly(self, A: NDArray[np.float64], out: NDArray[np.int64]) -> None:
        """Exact winners for many scans: one matrix product, then exact re-measurement of near ties."""
        wt = self._wt
        w2 = np.einsum("ij,ij->j", wt, wt)
        w2max = float(w2.max())
        with blas_threads(A.shape[0], wt.size):  # small maps: one BLAS thread is faster
            for lo in range(0, A.shape[0], _CHUNK):
                Xc = A[lo : lo + _CHUNK]
                x2 = np.einsum("ij,ij->i", Xc, Xc)
                # Rounding bound of |w|^2 - 2 w.x for two units compared (generous factor).
                tol = 16.0 * (self.dim + 4) * _EPS * (w2max + x2) + 1e-300
                K.winners_from_products(wt, Xc, Xc @ wt, w2, tol, out[lo : lo + _CHUNK])

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the whole state to one ``.npz`` file, atomically (see :mod:`habsom.state`)."""
        from habsom.state import save_state

        save_state(path, self)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> NoveltyFilter:
        """Read a filter written by :meth:`save`; raises :class:`~habsom.errors.StateFileError`."""
        from habsom.state import load_state

        return load_state(path)

    def with_params(self, **changes: Any) -> NoveltyFilter:
        """A copy of this filter, state included, with some hyper-parameters changed."""
        params = replace(self._params, **changes)
        return NoveltyFilter._from_state(self.weights, self.efficacy, params, self.n_learned)

    def __repr__(self) -> str:
        p = self._params
        return (
            f"NoveltyFilter(dim={self.dim}, rows={self.rows}, cols={self.cols}, eta={p.eta}, "
            f"radius={p.radius}, tau=({p.tau_winner}, {p.tau_neighbour}, {p.tau_recover}), "
            f"n_learned={self.n_learned})"
        )


def _as_float(x: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{what} must be numeric: {exc}") from None


def _as_finite_array(x: ArrayLike, what: str, *, ndim: int) -> NDArray[np.float64]:
    a = _as_float(x, what)
    if a.ndim != ndim:
        raise InputError(f"{what} must be {ndim}-d, got {a.ndim}-d array of shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        where = np.argwhere(bad)[0].tolist()
        raise InputError(f"{what} holds NaN or infinite values (first at index {tuple(where)})")
    return np.ascontiguousarray(a)
