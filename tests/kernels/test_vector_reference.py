"""The vectorised reference is ``tests/naive.py``'s arithmetic, bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from tests.kernels.streams import piecewise
from tests.kernels.vector_reference import VectorReference
from tests.naive import NaiveFilter


class _ProductSquare(float):
    """A float for which ``w - x`` stays one, and whose ``** 2`` is the product ``x * x``.

    ``tests/naive.py`` writes ``(w_i - v_i) ** 2``; on floats that is the C library's ``pow``,
    which is not always correctly rounded. Fed inputs of this type, the same code squares by
    multiplying, like the reference and the kernels, and computes everything else unchanged.
    """

    def __rsub__(self, other: float) -> _ProductSquare:
        return _ProductSquare(float(other) - float(self))

    def __pow__(self, k: Any, mod: None = None) -> float:
        assert k == 2
        return float(self) * float(self)


CASES: list[tuple[tuple[int, int, int], dict[str, Any]]] = [
    ((10, 10, 16), {}),
    ((3, 5, 2), {"radius": 2, "eta": 0.6}),
    ((1, 7, 4), {"eta_neighbour": 0.05}),
    ((4, 4, 3), {"stimulus": "distance", "tau_winner": 30.0, "tau_neighbour": 60.0}),
    ((2, 3, 5), {"alpha": 2.0, "y0": 0.7, "tau_winner": 2.5, "tau_neighbour": 9.0}),
]


@pytest.mark.parametrize(("shape", "params"), CASES, ids=lambda c: str(c))
def test_vector_reference_is_the_naive_arithmetic(
    shape: tuple[int, int, int], params: dict[str, Any]
) -> None:
    rng = np.random.default_rng(sum(shape))
    w0 = rng.random(shape)
    flat = w0.reshape(-1, shape[2])
    flat[1::2] = flat[0 : len(flat) - 1 : 2]  # twin units: ties from the first step on
    n = 600 if shape[2] == 16 else 1500
    X = np.vstack([piecewise(n // 2, shape[2], 1), rng.random((n - n // 2, shape[2]))])
    learn = rng.random(n) < 0.8
    forget = rng.random(n) < 0.5
    naive = NaiveFilter(w0.tolist(), **params)
    ref = VectorReference(w0, **params)
    for t in range(n):
        want = naive.step([_ProductSquare(x) for x in X[t]], bool(learn[t]), bool(forget[t]))
        assert ref.step(X[t], bool(learn[t]), bool(forget[t])) == want
    assert np.array_equal(ref.weights, np.array(naive.w))
    assert np.array_equal(ref.efficacy, np.array(naive.y))
    assert ref.ties > 0  # the piecewise-constant half made exact ties
