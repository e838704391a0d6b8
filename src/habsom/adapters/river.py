"""A River anomaly detector: :class:`HabSOMAnomaly` (needs ``habsom[river]``)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import KW_ONLY, dataclass
from typing import Any

import numpy as np
from river import base

from habsom.adapters._params import AdapterParams, documented, new_model
from habsom.core.protocol import NoveltyModel
from habsom.errors import InputError, ParameterError
from habsom.models.som import DEFAULT_COLS, DEFAULT_ROWS

__all__ = ["HabSOMAnomaly"]


@documented
@dataclass(eq=False, repr=False)
class HabSOMAnomaly(base.AnomalyDetector, AdapterParams):
    """A habsom novelty model (the habituating SOM of Marsland et al. 2000 by default) as a
    River anomaly detector.

    ``score_one`` is the model's novelty of ``x`` under its readout (the paper's: the
    efficacy of the unit that wins it, in ``[y0 - 1/alpha, y0]``), higher is more novel
    (River's convention). It is a non-learning trial: the model is the same after it as
    before. ``learn_one`` is one learning trial.

    **Grace period.** Until the model has learned ``grace_period`` scans (100 by default),
    ``score_one`` is 0.0 whatever ``x`` is: a model that has learned nothing has no notion of
    normal yet, and a score of "fully novel" would make River's anomaly filters
    (``QuantileFilter``, ``ThresholdFilter``, whose default ``protect_anomaly_detector=True``
    skips learning what scores as anomalous) refuse the model every scan it needs to learn
    from; River's ``GaussianScorer`` has the same grace. ``grace_period=0`` scores from the
    first scan on.

    **Features.** The features are those of the first ``learn_one``, in sorted order (so the
    order of a dict's keys does not matter). A dict that lacks one of them, in ``learn_one``
    or ``score_one``, is refused with an :class:`~habsom.errors.InputError` naming the
    missing keys (a sensor that did not report is not a reading of 0); a feature that
    appears later is ignored. Values should be scaled to about ``[0, 1]`` (the initial
    weights' range), e.g. with :func:`habsom.ranges_to_inputs` or River's
    ``preprocessing.MinMaxScaler``.

    Parameters
    ----------
    {model}
    grace_period : int, default=100
        Scans learned before ``score_one`` reports the model's novelty.
    {learning}
    seed : int, optional
        Seeds the initial weights.

    Examples
    --------
    >>> det = HabSOMAnomaly(seed=1, grace_period=0)
    >>> place = {"front": 0.9, "left": 0.1, "right": 0.5}
    >>> for _ in range(5):
    ...     det.learn_one(place)
    >>> unseen = {"front": 0.0, "left": 1.0, "right": 0.0}
    >>> round(det.score_one(place), 3), round(det.score_one(unseen), 3)
    (0.191, 1.0)
    >>> det.score_one({"front": 0.0, "left": 1.0})
    Traceback (most recent call last):
    ...
    habsom.errors.InputError: feature 'right' missing: the model learned 3 features ('front', 'left', 'right') and needs each of them

    References
    ----------
    Marsland, S., Nehmzow, U., Shapiro, J. (2000). A real-time novelty detector for a mobile
    robot. EUREL Advanced Robotics Systems Masterclass and Conference.
    """

    rows: int = DEFAULT_ROWS
    cols: int = DEFAULT_COLS
    _: KW_ONLY
    grace_period: int = 100
    seed: int | None = None

    def __post_init__(self) -> None:
        self._features: list[Any] | None = None
        self._filter: NoveltyModel | None = None

    @property
    def _is_stochastic(self) -> bool:
        return True

    @classmethod
    def _unit_test_params(cls) -> Iterator[dict[str, Any]]:
        yield {"rows": 4, "cols": 4, "seed": 0}
        yield {"rows": 3, "cols": 5, "forget": False, "seed": 1}

    def _vector(self, x: dict[Any, Any]) -> np.ndarray[Any, np.dtype[np.float64]]:
        assert self._features is not None
        missing = [k for k in self._features if k not in x]
        if missing:
            raise InputError(
                f"feature{'s' * (len(missing) > 1)} {', '.join(map(repr, missing))} missing:"
                f" the model learned {len(self._features)} features"
                f" ({', '.join(map(repr, self._features))}) and needs each of them"
            )
        return np.array([float(x[k]) for k in self._features], dtype=np.float64)

    def learn_one(self, x: dict[Any, Any]) -> None:
        """One learning trial on ``x``.

        Raises
        ------
        InputError
            ``x`` lacks one of the features of the first ``learn_one`` (named in the message).
        """
        if self._filter is None:
            g = self.grace_period
            if isinstance(g, bool) or not isinstance(g, int) or g < 0:
                raise ParameterError(f"grace_period={g!r} must be a non-negative integer")
            self._features = sorted(x, key=str)
            self._filter = new_model(self, len(self._features), self.seed)
        self._filter.step(self._vector(x), forget=self.forget)

    def score_one(self, x: dict[Any, Any]) -> float:
        """Novelty of ``x`` (higher is more novel); changes nothing the model has learned.

        0.0 until the model has learned ``grace_period`` scans.

        Raises
        ------
        InputError
            ``x`` lacks one of the features the model learned (named in the message).
        """
        if self._filter is None:
            return 0.0
        v = self._vector(x)  # checked in the grace period too: a missing feature is an error
        if self._filter.n_learned < self.grace_period:
            return 0.0
        return float(self._filter.score(v[None, :])[0])
