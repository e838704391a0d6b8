"""The GWR's hyper-parameters: one declared source for every default (the 2002 paper).

The habituation constants are validated by the shared
:class:`~habsom.core.habituation.HabituationParams` and the readout by the shared
:class:`~habsom.core.readout.ReadoutParams` (whose fields the GWR inherits); the GWR's own
defaults are Marsland, Shapiro & Nehmzow (2002)'s.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from habsom.core.habituation import HABITUATION_PARAMS, HabituationParams
from habsom.core.inputs import INPUT_LIMIT
from habsom.core.model_params import HabituatingParams
from habsom.core.params import Interval, Options, Param, Table
from habsom.core.readout import READOUT_PARAMS
from habsom.models.gwr import _kernels as K

__all__ = ["OWN_PARAMS", "PARAMS", "GWRParams"]

Auto = Literal["auto"]
_H = HabituationParams()
_RATE = (Interval(float, 0, 1),)
_COUNT = 1 << 24

#: The GWR's own hyper-parameters (the habituation and readout ones are shared).
OWN_PARAMS: Table = (
    Param(
        "activity_threshold",
        "a_T: a node is inserted when the activity exp(-D) is below it",
        (Interval(float, 0, 1, "right"), Options(("auto",))),
    ),
    Param(
        "firing_threshold",
        "h_T: only a winner whose firing counter is below it spawns a node",
        (Interval(float),),
    ),
    Param("eps_winner", "eps_b: learning rate of the winner", _RATE),
    Param("eps_neighbour", "eps_n: learning rate of the winner's graph neighbours", _RATE),
    Param("max_age", "a_max: edges older than this are removed", (Interval(int, 1, _COUNT),)),
    Param("max_nodes", "capacity: node slots, allocated once", (Interval(int, 2, _COUNT),)),
    Param(
        "calibration_window",
        "learning scans an 'auto' activity_threshold is calibrated on",
        (Interval(int, 2, _COUNT),),
    ),
    Param(
        "calibration_quantile",
        "quantile of consecutive-scan distances that sets an 'auto' activity_threshold",
        (Interval(float, 0, 1, "right"),),
    ),
)
#: Every parameter of the GWR, the fields of :class:`GWRParams` (its own, the habituation's,
#: the readout's).
PARAMS: Table = (*OWN_PARAMS[:4], *HABITUATION_PARAMS, *OWN_PARAMS[4:], *READOUT_PARAMS)


@dataclass(frozen=True)
class GWRParams(HabituatingParams):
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
        the winner is habituated). ``"auto"``: ``exp(-m)``, ``m`` the
        ``calibration_quantile`` quantile of the distances between consecutive scans of the
        first ``calibration_window`` learning scans: a node is added for an input further
        from its winner than consecutive scans nearly always are from each other.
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
        Learning scans an ``"auto"`` ``activity_threshold`` is calibrated on.
    calibration_quantile : float, default=0.9
        The quantile ``q`` of the distances between consecutive calibration scans that sets
        ``m`` (nearest rank: the ``ceil(q n)``-th smallest of ``n``).
    novelty, scale, scale_quantile, scale_window, scale_refresh
        The readout, as for every model (:class:`~habsom.core.readout.ReadoutParams`;
        the fields inherited from :class:`~habsom.core.readout.ReadoutFields`).
    """

    activity_threshold: float | Auto = 0.95
    firing_threshold: float = 0.1
    eps_winner: float = 0.1
    eps_neighbour: float = 0.01
    alpha: float = _H.alpha
    y0: float = _H.y0
    tau_winner: float = 1.0 / 0.3
    tau_neighbour: float = 1.0 / 0.1
    tau_recover: float = _H.tau_recover
    max_age: int = 50
    max_nodes: int = 1000
    calibration_window: int = 200
    calibration_quantile: float = 0.9

    OWN = OWN_PARAMS  # not a field: the table of the parameters below

    @property
    def calibrates(self) -> bool:
        """Whether ``activity_threshold`` is ``"auto"`` (calibrated on the first scans)."""
        return self.activity_threshold == "auto"

    def vector(self) -> NDArray[np.float64]:
        """The packed parameter vector the kernels read (an ``"auto"`` a_T starts at 0)."""
        r = self.readout
        p = np.zeros(K.N_PARAMS)
        p[K.P_AT] = 0.0 if self.calibrates else float(self.activity_threshold)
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
        p[K.P_CAL_QUANTILE] = self.calibration_quantile
        p[K.P_READOUT] = r.code
        p[K.P_FLOOR] = self.habituation.floor
        p[K.P_SCALE_AUTO] = 1.0 if r.auto else 0.0
        p[K.P_SCALE_QUANTILE] = r.scale_quantile
        p[K.P_SCALE_REFRESH] = r.scale_refresh
        p[K.P_LIMIT] = INPUT_LIMIT
        return p

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON-able dict (what a state file stores)."""
        return asdict(self)
