from __future__ import annotations

import numpy as np
import pytest

from habsom.core.habituation import curve, recovery_presentations


def test_constant_stimulus_closed_form() -> None:
    tau, alpha, y0 = 3.33, 1.05, 1.0
    y = curve(np.ones(50), tau=tau, alpha=alpha)
    n = np.arange(51)
    closed = (y0 - 1 / alpha) + (1 / alpha) * (1 - alpha / tau) ** n
    np.testing.assert_allclose(y, closed, rtol=0, atol=1e-12)


def test_paper_numbers() -> None:
    # "tau = 3.33, the synapse decreases to below 90% of its original value within 5 iterations"
    y = curve(np.ones(5), tau=3.33)
    assert y[5] < 0.9
    # "a perception will recover from complete habituation in about 280 presentations"
    full = 1.0 - 1 / 1.05
    rec = curve(np.zeros(400), tau=100.0, y_start=full)
    first = int(np.argmax(rec >= 0.95))
    assert first == recovery_presentations(tau=100.0) == 280


def test_larger_tau_is_slower() -> None:
    s = np.ones(30)
    assert (curve(s, tau=14.33)[1:] > curve(s, tau=3.33)[1:]).all()


@pytest.mark.parametrize("tau", [1.0, 0.5, -3.0, float("nan"), float("inf")])
def test_refuses_bad_tau(tau: float) -> None:
    with pytest.raises(ValueError, match="tau"):
        curve([1.0], tau=tau)


def test_refuses_bad_stimulus() -> None:
    with pytest.raises(ValueError, match="NaN"):
        curve([1.0, float("nan")], tau=5.0)
    with pytest.raises(ValueError, match="1-d"):
        curve([[1.0]], tau=5.0)
