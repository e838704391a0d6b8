"""A scikit-learn novelty detector: :class:`HabSOMNovelty` (needs ``habsom[sklearn]``)."""

from __future__ import annotations

import numbers
from dataclasses import KW_ONLY, dataclass
from typing import Any, Literal, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, OutlierMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from habsom.adapters._params import AdapterParams, documented, new_model
from habsom.core.protocol import NoveltyModel
from habsom.errors import ParameterError
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS

__all__ = ["AUTO_CONTAMINATION", "HabSOMNovelty"]

#: The share of the training rows that ``contamination="auto"`` takes as outliers.
AUTO_CONTAMINATION = 0.05


@documented
@dataclass(eq=False, repr=False)
class HabSOMNovelty(OutlierMixin, BaseEstimator, AdapterParams):  # type: ignore[misc]  # sklearn is untyped
    """A habsom novelty model (the habituating SOM of Marsland et al. 2000 by default) with
    scikit-learn's outlier interface.

    ``fit`` starts a fresh model and learns the rows of ``X`` in order (one learning trial
    each); ``partial_fit`` goes on learning from where it stands, so the estimator can follow
    a stream. Scoring is a non-learning trial: it never changes the model, so
    ``score_samples`` of a row does not depend on the other rows or their order.

    Sign conventions are scikit-learn's: the model's novelty ``n`` (higher is more novel) is
    turned into ``score_samples = -n``, higher is more normal, and
    ``decision_function = score_samples - offset_`` with ``offset_ = -threshold_``, so
    ``decision_function = threshold_ - n``: negative for outliers. ``predict`` is ``-1``
    where ``n > threshold_`` (novel), else ``+1``.

    Parameters
    ----------
    {model}
    contamination : "auto" or float, default="auto"
        The expected fraction of outliers in the training rows, as in
        :class:`~sklearn.ensemble.IsolationForest`: after learning, ``offset_`` is that
        percentile of the training rows' ``score_samples`` (scored without learning, once
        every row has been learned), so about that fraction of them is predicted ``-1``
        (fewer where many rows share the threshold's novelty: a tie is an inlier). A float
        in ``(0, 0.5]``, or ``"auto"``: :data:`AUTO_CONTAMINATION` (0.05), whatever the
        model and readout. ``partial_fit`` sets it from the rows of its last call.
    threshold : float, optional
        An absolute novelty threshold instead (a row is an outlier where its novelty is
        above it), for a threshold chosen by hand; then ``contamination`` must be
        ``"auto"``. The paper's readout and constants give novelty below 0.5 to a unit that
        has won about three times in a row and ``y0 = 1`` to one that has never won; the
        other readouts have other scales, which is why the default is calibrated.
    {learning}
    random_state : int, optional
        Seeds the initial weights.

    Attributes
    ----------
    filter_ : NoveltyModel
        The fitted model.
    threshold_ : float
        The novelty threshold in use (``threshold``, or calibrated on the training rows).
    offset_ : float
        ``-threshold_``.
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

    rows: int = DEFAULT_ROWS
    cols: int = DEFAULT_COLS
    _: KW_ONLY
    contamination: float | Literal["auto"] = "auto"
    threshold: float | None = None
    random_state: int | None = None

    def _new_model(self, dim: int) -> NoveltyModel:
        c, t = self.contamination, self.threshold
        if not (c == "auto" or (_real(c) and 0 < c <= 0.5)):
            raise ParameterError(f"contamination={c!r} must be 'auto' or a float in (0, 0.5]")
        if t is not None and not (_real(t) and np.isfinite(t)):
            raise ParameterError(f"threshold={t!r} must be a finite number or None")
        if t is not None and c != "auto":
            raise ParameterError(
                f"threshold={t!r} and contamination={c!r}: give one of them (a threshold by"
                " hand, or the share of training rows that sets it)"
            )
        return new_model(self, dim, self.random_state)

    def _set_threshold(self, A: NDArray[np.float64]) -> None:
        if self.threshold is not None:
            self.offset_ = -float(self.threshold)
        else:
            c = AUTO_CONTAMINATION if self.contamination == "auto" else self.contamination
            scores = -self.filter_.score(A)
            self.offset_ = float(np.percentile(scores, 100.0 * float(c)))
        self.threshold_ = -self.offset_

    def fit(self, X: ArrayLike, y: Any = None) -> Self:
        """Start a fresh model and learn the rows of ``X`` in order; ``y`` is ignored."""
        A = validate_data(self, X, dtype=np.float64)
        self.filter_ = self._new_model(A.shape[1])
        self.filter_.process(A, forget=self.forget)
        self._set_threshold(A)
        return self

    def partial_fit(self, X: ArrayLike, y: Any = None) -> Self:
        """Learn the rows of ``X`` in order, continuing from the current state."""
        first = not hasattr(self, "filter_")
        A = validate_data(self, X, dtype=np.float64, reset=first)
        if first:
            self.filter_ = self._new_model(A.shape[1])
        self.filter_.process(A, forget=self.forget)
        self._set_threshold(A)
        return self

    def novelty_samples(self, X: ArrayLike) -> NDArray[np.float64]:
        """The model's novelty of each row (a non-learning trial: nothing changes)."""
        check_is_fitted(self)
        A = validate_data(self, X, dtype=np.float64, reset=False)
        return self.filter_.score(A)

    def score_samples(self, X: ArrayLike) -> NDArray[np.float64]:
        """``-novelty``: higher is more normal (scikit-learn's convention)."""
        return -self.novelty_samples(X)

    def decision_function(self, X: ArrayLike) -> NDArray[np.float64]:
        """``score_samples - offset_ = threshold_ - novelty``: negative for outliers."""
        return self.score_samples(X) - self.offset_

    def predict(self, X: ArrayLike) -> NDArray[np.int64]:
        """``+1`` for inliers (novelty at most ``threshold_``), ``-1`` for outliers."""
        return np.where(self.decision_function(X) >= 0, 1, -1).astype(np.int64)

    def __setstate__(self, state: dict[str, Any]) -> None:
        # An unpickled model may hold read-only (memory-mapped) arrays: give it its own.
        super().__setstate__(state)
        if hasattr(self, "filter_"):
            self.filter_ = self.filter_.copy()

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = False
        return tags


def _real(v: object) -> bool:
    """Whether ``v`` is a real number (``True`` and ``False`` are not)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool)
