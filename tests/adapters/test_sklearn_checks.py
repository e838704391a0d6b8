"""scikit-learn's own estimator checks on :class:`HabSOMNovelty`."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sklearn.utils.estimator_checks import parametrize_with_checks

from habsom.adapters.sklearn import HabSOMNovelty

# Checks that cannot apply to an online novelty detector, with the reason.
# Both assert that ``predict`` on the very rows just learned flags some of them as outliers
# (they presume a threshold set from a contamination fraction of the training set). The
# habituating map's threshold is an absolute novelty: after learning every training row, each
# one's winner is habituated and all are rightly +1 (familiar). See test_sklearn.py for the
# outlier behaviour on rows the map has not learned.
_TRAIN_ALL_FAMILIAR = (
    "novelty is absolute, not a rank: a map that has learned every training row rates all "
    "of them familiar (+1), so the check's demand for -1 among the training rows cannot hold"
)
EXPECTED_FAILED: dict[str, str] = {
    "check_outliers_train": _TRAIN_ALL_FAMILIAR,
    "check_outliers_fit_predict": _TRAIN_ALL_FAMILIAR,
}


@parametrize_with_checks(  # type: ignore[untyped-decorator]
    [HabSOMNovelty(rows=4, cols=4, random_state=0)],
    expected_failed_checks=lambda est: EXPECTED_FAILED,
)
def test_sklearn_compatible(estimator: Any, check: Callable[[Any], None]) -> None:
    check(estimator)
