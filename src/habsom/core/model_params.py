"""What every model's parameter record shares: its own table checked, the readout's fields,
and the habituation and readout parameters it carries as the shared parameter objects."""

from __future__ import annotations

from dataclasses import fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from habsom.core.habituation import HabituationParams, check_efficacy_range
from habsom.core.inputs import INPUT_LIMIT
from habsom.core.params import Table, check
from habsom.core.readout import ReadoutFields, ReadoutParams
from habsom.errors import ParameterError

__all__ = ["HabituatingParams"]

#: Slack for an efficacy's bounds: the Euler step may round a last bit past them.
_SLACK = 1e-12


class HabituatingParams(ReadoutFields):
    """A base of a model's frozen parameter dataclass, whose fields include those of
    :class:`~habsom.core.habituation.HabituationParams` and the readout's (inherited from
    :class:`~habsom.core.readout.ReadoutFields`, defaults included); ``OWN`` is the table of
    the model's own.

    Beyond each parameter's own range, the efficacies' range ``[y0 - 1/alpha, y0]`` must lie
    within ``+-INPUT_LIMIT`` (the largest magnitude a model computes with) and be no single
    number (a ``y0`` so large that ``y0 - 1/alpha`` rounds to ``y0``).
    """

    OWN: ClassVar[Table] = ()

    def __post_init__(self) -> None:
        check(self, self.OWN)
        h = self.habituation
        self.readout  # noqa: B018  (validates)
        check_efficacy_range(h.alpha, h.y0)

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

    def check_efficacy(self, y: NDArray[Any], *, unit_stimulus: bool = True) -> None:
        """Raise :class:`~habsom.errors.ParameterError` unless every efficacy ``y`` lies where these parameters keep
        it: in ``[y0 - 1/alpha, y0]`` under the unit stimulus, at most ``y0`` and at least
        ``-INPUT_LIMIT`` under a larger one (which habituates further).

        A state file's efficacies are checked so (an efficacy outside would be read out as
        a novelty outside the readout's range)."""
        h = self.habituation
        lo = h.floor if unit_stimulus else -INPUT_LIMIT
        slack = _SLACK * max(1.0, abs(h.y0), abs(lo))
        a = np.asarray(y, dtype=np.float64)
        if not (np.isfinite(a).all() and (a >= lo - slack).all() and (a <= h.y0 + slack).all()):
            raise ParameterError(
                f"efficacy outside [{lo:.6g}, {h.y0:.6g}] (y0 - 1/alpha to y0 with y0={h.y0!r},"
                f" alpha={h.alpha!r})"
                if unit_stimulus
                else f"efficacy outside [{lo:.6g}, {h.y0:.6g}] (at most y0={h.y0!r})"
            )
