"""``process`` and ``trace`` of :class:`~habsom.core.batch.BatchModel`: what each asks of the
model's ``_batch`` and what it returns of the trace."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from habsom import NoveltyFilter
from habsom.core.batch import BatchModel
from habsom.core.protocol import Trace
from habsom.models.gwr import GrowingNoveltyFilter


class _Recorder(BatchModel):
    """A batch hook that records how it is called and answers with numbered rows."""

    def __init__(self) -> None:
        self.calls: list[dict[str, Any]] = []

    def _batch(self, X: ArrayLike, *, learn: bool, forget: bool, measure: bool) -> Trace:
        self.calls.append({"learn": learn, "forget": forget, "measure": measure})
        n = len(np.asarray(X))
        i = np.arange(n, dtype=np.float64)
        return Trace(i / 10, i.astype(np.int64), i + 0.5, i + 0.25)


def test_process_asks_for_no_measures_and_returns_novelty_or_winners_too() -> None:
    m = _Recorder()
    novelty = m.process(np.zeros((3, 2)), forget=False)
    assert np.array_equal(novelty, [0.0, 0.1, 0.2])
    novelty, winners = m.process(np.zeros((2, 2)), learn=False, return_winners=True)
    assert np.array_equal(novelty, [0.0, 0.1]) and winners.tolist() == [0, 1]
    assert m.calls == [
        {"learn": True, "forget": False, "measure": False},
        {"learn": False, "forget": True, "measure": False},
    ]


def test_trace_asks_for_measures_and_returns_the_whole_trace() -> None:
    m = _Recorder()
    t = m.trace(np.zeros((2, 2)), learn=False, forget=False)
    assert t.distance.tolist() == [0.5, 1.5] and t.efficacy.tolist() == [0.25, 1.25]
    assert m.calls == [{"learn": False, "forget": False, "measure": True}]


def test_both_models_take_process_and_trace_from_the_base() -> None:
    for cls in (NoveltyFilter, GrowingNoveltyFilter):
        assert issubclass(cls, BatchModel)
        assert "process" not in vars(cls) and "trace" not in vars(cls), cls.__name__
        assert cls.process.__doc__ and "Returns" in cls.process.__doc__
