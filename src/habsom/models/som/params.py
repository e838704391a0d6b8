"""The SOM's hyper-parameters (:class:`FilterParams`), defaults from the paper."""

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
from habsom.models.som import _kernels as K

__all__ = [
    "DEFAULT_COLS",
    "DEFAULT_ROWS",
    "MAP_PARAMS",
    "OWN_PARAMS",
    "PARAMS",
    "FilterParams",
    "Stimulus",
]

Stimulus = Literal["unit", "distance"]

#: The paper's map: 10 x 10 units.
DEFAULT_ROWS = 10
DEFAULT_COLS = 10
_MAX_RADIUS = 2**63 - 1
_H = HabituationParams()
_RATE = (Interval(float, 0, 1),)

#: The map's size: keywords of :class:`~habsom.models.som.NoveltyFilter`, not of its
#: parameters (a saved map keeps its size).
MAP_PARAMS: Table = (
    Param("rows", "map rows", (Interval(int, 1),), fixed=True),
    Param("cols", "map columns", (Interval(int, 1),), fixed=True),
)
#: The SOM's own hyper-parameters (the habituation and readout ones are shared).
OWN_PARAMS: Table = (
    Param("eta", "learning rate of the winner (the paper: 0 <= eta <= 1)", _RATE),
    Param("eta_neighbour", "learning rate of the winner's neighbours (None: eta)", (*_RATE, None)),
    Param(
        "radius",
        "neighbourhood radius (Chebyshev grid units)",
        (Interval(int, 0, _MAX_RADIUS),),
    ),
    Param(
        "stimulus",
        "habituating stimulus: 1 ('unit') or the unit's distance ('distance')",
        (Options(("unit", "distance")),),
    ),
)
#: Every parameter of the SOM: the map size, then the fields of :class:`FilterParams` (its
#: own, the habituation's, the readout's).
PARAMS: Table = (
    *MAP_PARAMS,
    *OWN_PARAMS[:3],
    *HABITUATION_PARAMS,
    OWN_PARAMS[3],
    *READOUT_PARAMS,
)


@dataclass(frozen=True)
class FilterParams(HabituatingParams):
    """The filter's hyper-parameters, defaults from the paper. See :class:`NoveltyFilter`.

    The habituation defaults are those of :class:`~habsom.core.habituation.HabituationParams`;
    the readout's fields (``novelty``, ``scale``, ...) are inherited, defaults included, from
    :class:`~habsom.core.readout.ReadoutFields`: each default is declared once.
    """

    eta: float = 0.25
    eta_neighbour: float | None = None
    radius: int = 1
    alpha: float = _H.alpha
    y0: float = _H.y0
    tau_winner: float = _H.tau_winner
    tau_neighbour: float = _H.tau_neighbour
    tau_recover: float = _H.tau_recover
    stimulus: Stimulus = "unit"

    OWN = OWN_PARAMS  # not a field: the table of the parameters below

    def vector(self) -> NDArray[np.float64]:
        """The packed parameter vector the kernels read."""
        r = self.readout
        p = np.zeros(K.N_PARAMS)
        p[K.P_ETA] = self.eta
        p[K.P_ETA_NB] = self.eta if self.eta_neighbour is None else self.eta_neighbour
        p[K.P_ALPHA] = self.alpha
        p[K.P_Y0] = self.y0
        p[K.P_TAU_WINNER] = self.tau_winner
        p[K.P_TAU_NEIGHBOUR] = self.tau_neighbour
        p[K.P_TAU_RECOVER] = self.tau_recover
        p[K.P_RADIUS] = min(int(self.radius), 2**31)  # any radius beyond the map acts alike
        p[K.P_STIMULUS] = 1.0 if self.stimulus == "distance" else 0.0
        p[K.P_READOUT] = r.code
        p[K.P_AUTO] = 1.0 if r.auto else 0.0
        p[K.P_QUANTILE] = r.scale_quantile
        p[K.P_REFRESH] = r.scale_refresh
        p[K.P_FLOOR] = self.habituation.floor
        p[K.P_LIMIT] = INPUT_LIMIT
        return p

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
