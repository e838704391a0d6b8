"""The GWR's hyper-parameters: one declared source for every default (the 2002 paper)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from habsom.habituation import check_time_constant
from habsom.models.base import NOVELTY_READOUTS, NoveltyReadout
from habsom.models.gwr import _kernels as K

__all__ = ["GWRParams"]

Auto = Literal["auto"]


@dataclass(frozen=True)
class GWRParams:
    """Hyper-parameters of :class:`~habsom.models.gwr.GrowingNoveltyFilter`.

    Defaults from Marsland, Shapiro & Nehmzow (2002). The paper gives the habituation
    constants as rates, ``tau_b = 0.3`` and ``tau_n = 0.1`` in ``dh/dt = tau (alpha (h0 -
    h) - S)``; this project writes Stanley's equation ``tau dy/dt = alpha (y0 - y) - S``, so
    they are the time constants ``tau_winner = 1/0.3 = 3.33`` and ``tau_neighbour = 1/0.1 =
    10`` presentations.

    Attributes
    ----------
    activity_threshold : float or "auto", default=0.95
        ``a_T``: a node is inserted when the activity ``exp(-|x - w_s|)`` is below it (and
        the winner is habituated). ``"auto"``: ``exp(-m)``, ``m`` the median distance between
        consecutive scans of the first ``calibration_window`` learning scans.
    firing_threshold : float, default=0.1
        ``h_T``: only a winner whose firing counter is below it can spawn a node.
    eps_winner, eps_neighbour : float, default=0.1, 0.01
        ``eps_b``, ``eps_n``: learning rates of the winner and its graph neighbours.
    alpha, y0 : float, default=1.05, 1.0
        Habituation's recovery constant and the resting firing counter ``h0``.
    tau_winner, tau_neighbour : float, default=10/3, 10.0
        Habituation time constants (presentations) of the winner and its neighbours.
    tau_recover : float, default=100.0
        Recovery time constant of every other node when forgetting (not in the 2002 paper;
        the habituating SOM's forgetting).
    max_age : int, default=50
        ``a_max``: edges older than this are removed.
    max_nodes : int, default=1000
        Capacity: slots for nodes, allocated once.
    calibration_window : int, default=200
        Learning scans the ``"auto"`` settings are calibrated on.
    calibration_quantile : float, default=0.9
        The quantile ``q`` of the distances between consecutive calibration scans that sets
        ``m`` (nearest rank: the ``ceil(q n)``-th smallest of ``n``).
    novelty : {"efficacy", "mismatch", "combined"}, default="efficacy"
        The readout (see :mod:`habsom.models.base`).
    scale : float or "auto", default="auto"
        Distance scale of the mismatch readout; ``"auto"``: ``m`` as for ``activity_threshold``.
    """

    activity_threshold: float | Auto = 0.95
    firing_threshold: float = 0.1
    eps_winner: float = 0.1
    eps_neighbour: float = 0.01
    alpha: float = 1.05
    y0: float = 1.0
    tau_winner: float = 1.0 / 0.3
    tau_neighbour: float = 10.0
    tau_recover: float = 100.0
    max_age: int = 50
    max_nodes: int = 1000
    calibration_window: int = 200
    calibration_quantile: float = 0.9
    novelty: NoveltyReadout = "efficacy"
    scale: float | Auto = "auto"

    def __post_init__(self) -> None:
        for name in (
            "firing_threshold",
            "eps_winner",
            "eps_neighbour",
            "alpha",
            "y0",
            "tau_winner",
            "tau_neighbour",
            "tau_recover",
        ):
            _number(name, getattr(self, name))
        for name in ("activity_threshold", "scale"):
            value = getattr(self, name)
            if value != "auto":
                _number(name, value)
        a_t = self.activity_threshold
        if a_t != "auto" and not 0.0 < float(a_t) <= 1.0:
            raise ValueError(f"activity_threshold={a_t!r} must lie in (0, 1] or be 'auto'")
        if self.scale != "auto" and not float(self.scale) > 0.0:
            raise ValueError(f"scale={self.scale!r} must be positive or 'auto'")
        for name in ("eps_winner", "eps_neighbour"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name}={getattr(self, name)!r} must lie in [0, 1]")
        if self.y0 <= 0:
            raise ValueError(f"y0={self.y0!r} must be positive")
        for name in ("tau_winner", "tau_neighbour", "tau_recover"):
            check_time_constant(name, getattr(self, name), self.alpha)
        for name, low in (("max_age", 1), ("max_nodes", 2), ("calibration_window", 2)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"{name}={value!r} must be an integer")
            if value < low:
                raise ValueError(f"{name}={value!r} must be at least {low}")
        q = self.calibration_quantile
        if isinstance(q, bool) or not isinstance(q, (int, float)) or not 0.0 < q <= 1.0:
            raise ValueError(f"calibration_quantile={q!r} must lie in (0, 1]")
        if self.novelty not in NOVELTY_READOUTS:
            raise ValueError(
                f"novelty={self.novelty!r} must be one of {', '.join(NOVELTY_READOUTS)}"
            )

    @property
    def calibrates(self) -> bool:
        """Whether any setting is ``"auto"`` (calibrated on the first learning scans)."""
        return self.activity_threshold == "auto" or self.scale == "auto"

    def vector(self) -> NDArray[np.float64]:
        """The packed parameter vector the kernels read (``"auto"`` values start at 0)."""
        p = np.zeros(K.N_PARAMS)
        a_auto = self.activity_threshold == "auto"
        s_auto = self.scale == "auto"
        p[K.P_AT] = 0.0 if a_auto else float(self.activity_threshold)
        p[K.P_HT] = self.firing_threshold
        p[K.P_EPS_B] = self.eps_winner
        p[K.P_EPS_N] = self.eps_neighbour
        p[K.P_ALPHA] = self.alpha
        p[K.P_H0] = self.y0
        p[K.P_TAU_B] = self.tau_winner
        p[K.P_TAU_N] = self.tau_neighbour
        p[K.P_TAU_R] = self.tau_recover
        p[K.P_AMAX] = self.max_age
        p[K.P_WINDOW] = self.calibration_window if self.calibrates else 0
        p[K.P_READOUT] = NOVELTY_READOUTS.index(self.novelty)
        p[K.P_SCALE] = 0.0 if s_auto else float(self.scale)
        p[K.P_AT_AUTO] = float(a_auto)
        p[K.P_SCALE_AUTO] = float(s_auto)
        p[K.P_QUANTILE] = self.calibration_quantile
        return p

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-able dict (what a state file stores)."""
        return asdict(self)


def _number(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name}={value!r} must be a number")
    if not math.isfinite(value):
        raise ValueError(f"{name}={value!r} must be finite")
