"""A scikit-learn novelty detector: :class:`HabSOMNovelty` (needs ``habsom[sklearn]``)."""

from __future__ import annotations

from typing import Any, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, OutlierMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from habsom.adapters._params import new_filter
from habsom.filter import NoveltyFilter, Stimulus

__all__ = ["HabSOMNovelty"]


class HabSOMNovelty(OutlierMixin, BaseEstimator):  # type: ignore[misc]  # sklearn is untyped
    """The habituating SOM of Marsland et al. (2000) with scikit-learn's outlier interface.

    ``fit`` starts a fresh filter and learns the rows of ``X`` in order (one learning trial
    each); ``partial_fit`` goes on learning from where it stands, so the estimator can follow
    a stream. Scoring is a non-learning trial: it never changes the filter, so
    ``score_samples`` of a row does not depend on the other rows or their order.

    Sign conventions are scikit-learn's: the filter's novelty ``n`` (the winning unit's
    efficacy, in ``[y0 - 1/alpha, y0]``) is turned into ``score_samples = -n``, higher is
    more normal, and ``decision_function = score_samples - offset_`` with
    ``offset_ = -threshold``, so ``decision_function = threshold - n``: negative for
    outliers. ``predict`` is ``-1`` where ``n >= threshold`` (novel), else ``+1``.

    Parameters
    ----------
    rows, cols : int, default=10
        Map size.
    threshold : float, default=0.5
        Novelty at or above which a row is an outlier. A unit that has won about three
        times in a row with the paper's constants has novelty below 0.5; a unit that has
        never won has novelty ``y0 = 1``.
    forget : bool, default=True
        Let units outside the winner's neighbourhood recover while learning.
    eta, eta_neighbour, radius, alpha, y0, tau_winner, tau_neighbour, tau_recover, stimulus
        As in :class:`habsom.NoveltyFilter` (the paper's values by default).
    random_state : int, optional
        Seeds the initial weights.

    Attributes
    ----------
    filter_ : NoveltyFilter
        The fitted filter.
    offset_ : float
        ``-threshold``.
    n_features_in_ : int

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = np.tile(rng.random((3, 8)), (40, 1))       # three places, seen 40 times each
    >>> est = HabSOMNovelty(random_state=0).fit(X)
    >>> est.predict(np.vstack([X[:3], 1.0 - X[:1]])).tolist()
    [1, 1, 1, -1]
    """

    def __init__(
        self,
        rows: int = 10,
        cols: int = 10,
        *,
        threshold: float = 0.5,
        forget: bool = True,
        eta: float = 0.25,
        eta_neighbour: float | None = None,
        radius: int = 1,
        alpha: float = 1.05,
        y0: float = 1.0,
        tau_winner: float = 3.33,
        tau_neighbour: float = 14.33,
        tau_recover: float = 100.0,
        stimulus: Stimulus = "unit",
        random_state: int | None = None,
    ) -> None:
        self.rows = rows
        self.cols = cols
        self.threshold = threshold
        self.forget = forget
        self.eta = eta
        self.eta_neighbour = eta_neighbour
        self.radius = radius
        self.alpha = alpha
        self.y0 = y0
        self.tau_winner = tau_winner
        self.tau_neighbour = tau_neighbour
        self.tau_recover = tau_recover
        self.stimulus = stimulus
        self.random_state = random_state

    def _new_filter(self, dim: int) -> NoveltyFilter:
        return new_filter(self, dim, self.random_state)

    def fit(self, X: ArrayLike, y: Any = None) -> Self:
        """Start a fresh filter and learn the rows of ``X`` in order; ``y`` is ignored."""
        A = validate_data(self, X, dtype=np.float64)
        self.filter_ = self._new_filter(A.shape[1])
        self.offset_ = -float(self.threshold)
        self.filter_.process(A, forget=self.forget)
        return self

    def partial_fit(self, X: ArrayLike, y: Any = None) -> Self:
        """Learn the rows of ``X`` in order, continuing from the current state."""
        first = not hasattr(self, "filter_")
        A = validate_data(self, X, dtype=np.float64, reset=first)
        if first:
            self.filter_ = self._new_filter(A.shape[1])
        self.offset_ = -float(self.threshold)
        self.filter_.process(A, forget=self.forget)
        return self

    def novelty(self, X: ArrayLike) -> NDArray[np.float64]:
        """The filter's novelty of each row (a non-learning trial: nothing changes)."""
        check_is_fitted(self)
        A = validate_data(self, X, dtype=np.float64, reset=False)
        out: NDArray[np.float64] = self.filter_.process(A, learn=False)
        return out

    def score_samples(self, X: ArrayLike) -> NDArray[np.float64]:
        """``-novelty``: higher is more normal (scikit-learn's convention)."""
        return -self.novelty(X)

    def decision_function(self, X: ArrayLike) -> NDArray[np.float64]:
        """``score_samples - offset_ = threshold - novelty``: negative for outliers."""
        return self.score_samples(X) - self.offset_

    def predict(self, X: ArrayLike) -> NDArray[np.int64]:
        """``+1`` for inliers (novelty below ``threshold``), ``-1`` for outliers."""
        return np.where(self.decision_function(X) > 0, 1, -1).astype(np.int64)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # An unpickled filter may hold read-only (memory-mapped) arrays: give it its own.
        super().__setstate__(state)
        if hasattr(self, "filter_"):
            self.filter_ = self.filter_.copy()

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        return tags
