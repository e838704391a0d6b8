"""The SOM's hyper-parameters (:class:`FilterParams`), defaults from the paper."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from habsom.core.habituation import HabituationParams
from habsom.core.inputs import INPUT_LIMIT
from habsom.core.protocol import NoveltyReadout
from habsom.core.readout import ReadoutParams, Scale
from habsom.errors import ParameterError
from habsom.models.som import _kernels as K

__all__ = ["DEFAULT_COLS", "DEFAULT_ROWS", "FilterParams", "Stimulus"]

Stimulus = Literal["unit", "distance"]

#: The paper's map: 10 x 10 units.
DEFAULT_ROWS = 10
DEFAULT_COLS = 10
_MAX_RADIUS = 2**63 - 1
_H = HabituationParams()
_R = ReadoutParams()


@dataclass(frozen=True)
class FilterParams:
    """The filter's hyper-parameters, defaults from the paper. See :class:`NoveltyFilter`.

    The habituation defaults are those of :class:`~habsom.core.habituation.HabituationParams`,
    the readout defaults those of :class:`~habsom.core.readout.ReadoutParams`: each
    default is declared once.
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
    novelty: NoveltyReadout = _R.novelty
    scale: Scale = _R.scale
    scale_quantile: float = _R.scale_quantile
    scale_window: int = _R.scale_window
    scale_refresh: int = _R.scale_refresh

    def __post_init__(self) -> None:
        for name in ("eta", "eta_neighbour"):
            value = getattr(self, name)
            if value is None and name == "eta_neighbour":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{name}={value!r} must be a number")
            if not 0.0 <= value <= 1.0:
                raise ParameterError(
                    f"{name}={value!r} must lie in [0, 1] (the paper: 0 <= eta <= 1)"
                )
        if isinstance(self.radius, bool) or not isinstance(self.radius, (int, np.integer)):
            raise ParameterError(f"radius={self.radius!r} must be an integer number of grid units")
        if not 0 <= self.radius <= _MAX_RADIUS:
            raise ParameterError(f"radius={self.radius!r} must lie in 0..2**63 - 1")
        self.habituation  # noqa: B018  (validates)
        if self.stimulus not in ("unit", "distance"):
            raise ParameterError(f"stimulus={self.stimulus!r} must be 'unit' or 'distance'")
        self.readout  # noqa: B018  (validates)

    @property
    def habituation(self) -> HabituationParams:
        """The habituation constants, as the shared parameter object."""
        return HabituationParams(
            **{f.name: getattr(self, f.name) for f in fields(HabituationParams)}
        )

    @property
    def readout(self) -> ReadoutParams:
        """The novelty readout, as the shared parameter object."""
        return ReadoutParams(**{f.name: getattr(self, f.name) for f in fields(ReadoutParams)})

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
