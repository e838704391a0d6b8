"""A River anomaly detector: :class:`HabSOMAnomaly` (needs ``habsom[river]``)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
from river import base

from habsom.adapters._params import new_filter
from habsom.filter import NoveltyFilter, Stimulus

__all__ = ["HabSOMAnomaly"]


class HabSOMAnomaly(base.AnomalyDetector):
    """The habituating SOM of Marsland et al. (2000) as a River anomaly detector.

    ``score_one`` is the filter's novelty of ``x``: the efficacy of the unit that wins it, in
    ``[y0 - 1/alpha, y0]``, higher is more novel (River's convention). It is a non-learning
    trial: the weights, efficacies and learning count are the same after it as before.
    Before any ``learn_one`` every input is fully novel (``y0``). ``learn_one`` is one
    learning trial.

    The features are those of the first ``learn_one``, in sorted order (so the order of a
    dict's keys does not matter); a feature missing later counts as 0, one that appears later
    is ignored. Values should be scaled to about ``[0, 1]`` (the initial weights' range), e.g.
    with :func:`habsom.ranges_to_inputs` or River's ``preprocessing.MinMaxScaler``.

    Parameters
    ----------
    rows, cols : int, default=10
        Map size.
    forget : bool, default=True
        Let units outside the winner's neighbourhood recover while learning.
    eta, eta_neighbour, radius, alpha, y0, tau_winner, tau_neighbour, tau_recover, stimulus
        As in :class:`habsom.NoveltyFilter` (the paper's values by default).
    seed : int, optional
        Seeds the initial weights.

    Examples
    --------
    >>> det = HabSOMAnomaly(seed=1)
    >>> place = {"front": 0.9, "left": 0.1, "right": 0.5}
    >>> det.score_one(place)
    1.0
    >>> for _ in range(5):
    ...     det.learn_one(place)
    >>> round(det.score_one(place), 3), round(det.score_one({"front": 0.0, "left": 1.0}), 3)
    (0.191, 1.0)

    References
    ----------
    Marsland, S., Nehmzow, U., Shapiro, J. (2000). A real-time novelty detector for a mobile
    robot. EUREL Advanced Robotics Systems Masterclass and Conference.
    """

    def __init__(
        self,
        rows: int = 10,
        cols: int = 10,
        *,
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
        seed: int | None = None,
    ) -> None:
        self.rows = rows
        self.cols = cols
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
        self.seed = seed
        self._features: list[Any] | None = None
        self._filter: NoveltyFilter | None = None

    @property
    def _is_stochastic(self) -> bool:
        return True

    @classmethod
    def _unit_test_params(cls) -> Iterator[dict[str, Any]]:
        yield {"rows": 4, "cols": 4, "seed": 0}
        yield {"rows": 3, "cols": 5, "forget": False, "seed": 1}

    def _vector(self, x: dict[Any, Any]) -> np.ndarray[Any, np.dtype[np.float64]]:
        assert self._features is not None
        return np.array([float(x.get(k, 0.0)) for k in self._features], dtype=np.float64)

    def learn_one(self, x: dict[Any, Any]) -> None:
        """One learning trial on ``x``."""
        if self._filter is None:
            self._features = sorted(x, key=str)
            self._filter = new_filter(self, len(self._features), self.seed)
        self._filter.step(self._vector(x), forget=self.forget)

    def score_one(self, x: dict[Any, Any]) -> float:
        """Novelty of ``x`` (higher is more novel); changes nothing the filter has learned."""
        if self._filter is None:
            return float(self.y0)
        return float(self._filter.process(self._vector(x)[None, :], learn=False)[0])
