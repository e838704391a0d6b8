"""scikit-learn's own estimator checks on :class:`HabSOMNovelty`, none expected to fail."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sklearn.utils.estimator_checks import parametrize_with_checks

from habsom.adapters.sklearn import HabSOMNovelty


@parametrize_with_checks(  # type: ignore[untyped-decorator]
    [
        HabSOMNovelty(rows=4, cols=4, random_state=0, contamination=0.1),
        HabSOMNovelty(rows=4, cols=4, random_state=0, contamination=0.1, novelty="combined"),
        HabSOMNovelty(model="gwr", random_state=0, contamination=0.1, novelty="combined"),
    ],
)
def test_sklearn_compatible(estimator: Any, check: Callable[[Any], None]) -> None:
    check(estimator)
