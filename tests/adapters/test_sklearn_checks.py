"""scikit-learn's own estimator checks on :class:`HabSOMNovelty`, none expected to fail."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from sklearn.utils.estimator_checks import estimator_checks_generator

from habsom.adapters.sklearn import HabSOMNovelty

#: Every check runs on the first, the paper's model and readout; the others, with the default
#: (calibrated) threshold, run the checks whose outcome depends on the model or the readout.
#: The paper's readout is given a contamination of 0.1: on these checks' small map its
#: training rows' novelties tie, so the default 5% share flags none of them (a tie is an
#: inlier), and ``check_outliers_fit_predict`` wants some flagged whatever the contamination.
ESTIMATORS = {
    "som": HabSOMNovelty(rows=4, cols=4, random_state=0, contamination=0.1),
    "som-combined": HabSOMNovelty(rows=4, cols=4, random_state=0, novelty="combined"),
    "gwr-combined": HabSOMNovelty(model="gwr", random_state=0, novelty="combined"),
}

#: Checks whose outcome the model and the readout cannot change: the estimator's parameters,
#: tags and repr, and input the adapter refuses (``validate_data``, before a model exists or
#: is called), identical for every configuration. Any other check (fitting, scoring, the
#: threshold, pickling, memory layouts, degenerate shapes, checks a newer scikit-learn adds)
#: runs on every configuration.
SAME_FOR_EVERY_MODEL = {
    "check_estimator_cloneable",
    "check_estimator_tags_renamed",
    "check_valid_tag_types",
    "check_estimator_repr",
    "check_no_attributes_set_in_init",
    "check_mixin_order",
    "check_parameters_default_constructible",
    "check_get_params_invariance",
    "check_set_params",
    "check_do_not_raise_errors_in_init_or_set_params",
    "check_estimators_unfitted",
    "check_complex_data",
    "check_dtype_object",
    "check_estimators_empty_data_messages",
    "check_estimators_nan_inf",
    "check_estimator_sparse_tag",
    "check_estimator_sparse_array",
    "check_estimator_sparse_matrix",
    "check_fit1d",
    "check_fit2d_predict1d",
    "check_n_features_in",
}


def _name(check: Callable[..., Any]) -> str:
    func = check.func if isinstance(check, functools.partial) else check
    return str(getattr(func, "__name__", func))


def _cases() -> Iterator[Any]:
    for i, (label, estimator) in enumerate(ESTIMATORS.items()):
        for est, check in estimator_checks_generator(estimator, legacy=True, mark=None):
            if i and _name(check) in SAME_FOR_EVERY_MODEL:
                continue
            extra = check.keywords if isinstance(check, functools.partial) else {}
            args = ",".join(f"{k}={v}" for k, v in extra.items())
            yield pytest.param(est, check, id=f"{label}-{_name(check)}" + f"({args})" * bool(args))


@pytest.mark.parametrize(("estimator", "check"), list(_cases()))
def test_sklearn_compatible(estimator: Any, check: Callable[[Any], None]) -> None:
    check(estimator)


def test_every_configuration_runs_the_checks_that_can_differ() -> None:
    names = {_name(c) for _, c in estimator_checks_generator(ESTIMATORS["som"], legacy=True)}
    assert names >= SAME_FOR_EVERY_MODEL  # no stale name: each still skips a real check
    assert "check_outliers_fit_predict" in names - SAME_FOR_EVERY_MODEL
