"""Stanley's model of a habituating synapse.

The synaptic efficacy ``y`` follows (Stanley 1976; eq. 3 of Marsland et al. 2000)

.. math::  \\tau \\frac{dy}{dt} = \\alpha (y_0 - y) - S(t),

integrated with one explicit Euler step per presentation,
``y <- y + (alpha (y0 - y) - S) / tau``. Under a constant stimulus ``S`` the efficacy decays
geometrically, by the factor ``1 - alpha / tau`` a step, towards ``y0 - S / alpha``; with
``S = 0`` it recovers towards ``y0`` at the same rate. The step is stable and monotone only
when ``tau >= alpha`` (otherwise the factor is negative and ``y`` overshoots), which is why
the filter refuses smaller time constants.

:func:`stanley_step` is the single definition of the update: the filter's compiled kernels
call it for every unit, and :func:`curve` iterates it for plotting and analysis.

References
----------
Stanley, J. C. (1976). Computer simulation of a model of habituation. Nature 261, 146-148.
Marsland, S., Nehmzow, U., Shapiro, J. (2000). A real-time novelty detector for a mobile
robot. EUREL Advanced Robotics Systems Masterclass and Conference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from habsom.core.inputs import INPUT_LIMIT
from habsom.core.params import Interval, Param, Table, by_name, check, check_value
from habsom.errors import ParameterError

__all__ = [
    "HABITUATION_PARAMS",
    "HabituationParams",
    "check_efficacy_range",
    "check_time_constant",
    "curve",
    "habituate",
    "recovery_presentations",
    "stanley_step",
]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def stanley_step(y: float, s: float, tau: float, alpha: float, y0: float) -> float:
    """One Euler step of ``tau dy/dt = alpha (y0 - y) - S``: ``y + (alpha (y0 - y) - s) / tau``."""
    return y + (alpha * (y0 - y) - s) / tau


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def habituate(
    y: np.ndarray,
    winner: int,
    s_winner: float,
    neighbours: np.ndarray,
    s_neighbours: np.ndarray,
    n_neighbours: int,
    tau_winner: float,
    tau_neighbour: float,
    tau_recover: float,
    alpha: float,
    y0: float,
    forget: bool,
    scratch: np.ndarray,
) -> None:
    """One habituation step of every synapse: the winner, its stimulated neighbours, the rest.

    The single habituation kernel of every model: a grid neighbourhood (the SOM) and graph
    edges (GWR) both arrive here as a list of neighbour indices.

    * the winner ``c = winner``: ``y_c <- stanley_step(y_c, s_winner, tau_winner)``;
    * each neighbour ``neighbours[k]`` (``k < n_neighbours``, never the winner, no
      repeats): ``stanley_step(y, s_neighbours[k], tau_neighbour)``;
    * with ``forget``, every other entry of ``y`` recovers: ``stanley_step(y, 0, tau_recover)``;
      without it they keep their value.

    All new values are computed from the old ones (the order of units does not matter);
    ``scratch`` needs room for ``n_neighbours + 1`` floats.
    """
    scratch[0] = stanley_step(y[winner], s_winner, tau_winner, alpha, y0)
    for k in range(n_neighbours):
        scratch[k + 1] = stanley_step(y[neighbours[k]], s_neighbours[k], tau_neighbour, alpha, y0)
    if forget:
        for j in range(y.shape[0]):
            y[j] = stanley_step(y[j], 0.0, tau_recover, alpha, y0)
    y[winner] = scratch[0]
    for k in range(n_neighbours):
        y[neighbours[k]] = scratch[k + 1]


@njit(cache=True, nogil=True, error_model="numpy")
def _curve(stimulus: np.ndarray, tau: float, alpha: float, y0: float, y_start: float) -> np.ndarray:
    n = stimulus.shape[0]
    y = np.empty(n + 1)
    y[0] = y_start
    for t in range(n):
        y[t + 1] = stanley_step(y[t], stimulus[t], tau, alpha, y0)
    return y


def check_time_constant(name: str, tau: float, alpha: float) -> None:
    """Raise :class:`~habsom.errors.ParameterError` unless ``tau >= alpha > 0``, both finite."""
    if not (math.isfinite(tau) and math.isfinite(alpha)):
        raise ParameterError(f"{name}={tau!r} and alpha={alpha!r} must be finite numbers")
    if alpha <= 0:
        raise ParameterError(f"alpha={alpha!r} must be positive")
    if tau <= 0:
        raise ParameterError(
            f"{name}={tau!r} must be a positive time constant (in presentations), at least"
            f" alpha={alpha!r}"
        )
    if tau < alpha:
        raise ParameterError(
            f"{name}={tau!r} is below alpha={alpha!r}: the Euler step y += (alpha (y0 - y) - S)"
            f" / tau would overshoot (factor 1 - alpha/tau = {1 - alpha / tau:.3g} < 0)"
        )


def check_efficacy_range(alpha: float, y0: float) -> None:
    """Raise :class:`~habsom.errors.ParameterError` unless the efficacies' range
    ``[y0 - 1/alpha, y0]`` lies within ``+-INPUT_LIMIT`` (the largest magnitude a model
    computes with) and is no single number (a ``y0`` so large that ``y0 - 1/alpha`` rounds
    to ``y0``). ``alpha`` and ``y0`` are positive and finite (:data:`HABITUATION_PARAMS`).

    >>> check_efficacy_range(1.05, 1e300)
    Traceback (most recent call last):
    ...
    habsom.errors.ParameterError: y0=1e+300 must be at most 1e+150, the largest magnitude a model computes with
    """
    floor = y0 - 1.0 / alpha
    if y0 > INPUT_LIMIT:
        raise ParameterError(
            f"y0={y0!r} must be at most {INPUT_LIMIT:g}, the largest magnitude a model"
            " computes with"
        )
    if floor < -INPUT_LIMIT:
        raise ParameterError(
            f"alpha={alpha!r} is so small that y0 - 1/alpha = {floor:.6g} is below"
            f" -{INPUT_LIMIT:g}, the largest magnitude a model computes with"
        )
    if not floor < y0:
        raise ParameterError(
            f"y0={y0!r} is so large against 1/alpha = {1 / alpha:.6g} that"
            " y0 - 1/alpha rounds to y0: the efficacies would have no range"
        )


_TAU = (Interval(float),)

#: The habituation's parameters (their defaults: the fields of :class:`HabituationParams`);
#: every time constant must also be ``>= alpha`` (:func:`check_time_constant`).
HABITUATION_PARAMS: Table = (
    Param("alpha", "recovery constant of the habituation", (Interval(float, 0, None, "neither"),)),
    Param("y0", "resting efficacy", (Interval(float, 0, None, "neither"),)),
    Param("tau_winner", "time constant of the winner (presentations), >= alpha", _TAU),
    Param("tau_neighbour", "time constant of the winner's neighbours, >= alpha", _TAU),
    Param("tau_recover", "time constant of recovery of every other unit, >= alpha", _TAU),
)


@dataclass(frozen=True)
class HabituationParams:
    """The constants of Stanley's habituation, shared by every model.

    The one declared source of the habituation defaults: the models, the adapters and the
    command line read them from here. Defaults are those of Marsland, Nehmzow & Shapiro
    (2000).

    Parameters
    ----------
    alpha : float, default=1.05
        Recovery constant, ``> 0``.
    y0 : float, default=1.0
        Resting efficacy, ``> 0``.
    tau_winner : float, default=3.33
        Time constant of the winner (presentations): "below 90% within 5 iterations".
    tau_neighbour : float, default=14.33
        Time constant of the winner's stimulated neighbours.
    tau_recover : float, default=100.0
        Time constant of recovery (forgetting) of every other unit: 280 presentations to
        regain 95% of ``y0``.

    Every time constant must be ``>= alpha`` (see :func:`check_time_constant`).
    """

    alpha: float = 1.05
    y0: float = 1.0
    tau_winner: float = 3.33
    tau_neighbour: float = 14.33
    tau_recover: float = 100.0

    def __post_init__(self) -> None:
        check(self, HABITUATION_PARAMS)
        for name in ("tau_winner", "tau_neighbour", "tau_recover"):
            check_time_constant(name, getattr(self, name), self.alpha)

    @property
    def floor(self) -> float:
        """``y0 - 1/alpha``: full habituation under the unit stimulus ``S = 1``."""
        return self.y0 - 1.0 / self.alpha


def curve(
    stimulus: ArrayLike,
    *,
    tau: float,
    alpha: float = 1.05,
    y0: float = 1.0,
    y_start: float | None = None,
) -> NDArray[np.float64]:
    """Efficacy of one synapse under a stimulus sequence.

    Parameters
    ----------
    stimulus : array_like of float, shape (T,)
        ``S(t)`` for each presentation.
    tau : float
        Time constant (presentations); must be ``>= alpha``.
    alpha : float, default=1.05
        Recovery rate constant.
    y0 : float, default=1.0
        Resting efficacy.
    y_start : float, optional
        Efficacy before the first presentation; ``y0`` when omitted.

    Returns
    -------
    ndarray of shape (T + 1,)
        ``y`` before each presentation, then after the last.

    Raises
    ------
    ParameterError
        ``alpha``, ``y0`` or ``tau`` outside what a model accepts (:data:`HABITUATION_PARAMS`,
        :func:`check_time_constant`, :func:`check_efficacy_range`).

    Examples
    --------
    The paper's Figure 1 stimulus: on for 60 steps, off for 40, on again.

    >>> S = [1.0] * 60 + [0.0] * 40 + [1.0] * 40
    >>> y = curve(S, tau=3.33)
    >>> round(float(y[60]), 4), round(float(y[100]), 4)
    (0.0476, 1.0)
    """
    s = np.asarray(stimulus, dtype=np.float64)
    if s.ndim != 1:
        raise ValueError(f"stimulus must be 1-d, got shape {s.shape}")
    if not np.isfinite(s).all():
        raise ValueError("stimulus holds NaN or infinite values")
    table = by_name(HABITUATION_PARAMS)
    check_value(table["alpha"], alpha)
    check_value(table["y0"], y0)
    check_time_constant("tau", tau, alpha)
    check_efficacy_range(alpha, y0)
    start = y0 if y_start is None else float(y_start)
    return np.asarray(_curve(np.ascontiguousarray(s), float(tau), float(alpha), float(y0), start))


def recovery_presentations(
    *,
    tau: float,
    alpha: float = 1.05,
    y0: float = 1.0,
    fraction: float = 0.95,
    stimulus: float = 1.0,
) -> int:
    """Presentations with ``S = 0`` for a fully habituated synapse to regain ``fraction * y0``.

    Full habituation is the fixed point ``y0 - stimulus / alpha`` of a constant stimulus.
    With the paper's ``tau = 100`` and ``alpha = 1.05`` this is 280, the paper's "about 280
    presentations".

    >>> recovery_presentations(tau=100.0)
    280
    """
    check_time_constant("tau", tau, alpha)
    if not 0 < fraction < 1:
        raise ValueError(f"fraction={fraction!r} must lie strictly between 0 and 1")
    gap0 = stimulus / alpha  # y0 - y at full habituation
    target = (1 - fraction) * y0
    if gap0 <= target:
        return 0
    return math.ceil(math.log(target / gap0) / math.log(1 - alpha / tau))
