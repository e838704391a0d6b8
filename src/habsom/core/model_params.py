"""What every model's parameter record shares: its own table checked, and the habituation
and readout parameters it carries as the shared parameter objects."""

from __future__ import annotations

from dataclasses import fields
from typing import ClassVar

from habsom.core.habituation import HabituationParams
from habsom.core.params import Table, check
from habsom.core.readout import ReadoutParams

__all__ = ["HabituatingParams"]


class HabituatingParams:
    """A base of a model's frozen parameter dataclass, whose fields include those of
    :class:`~habsom.core.habituation.HabituationParams` and
    :class:`~habsom.core.readout.ReadoutParams`; ``OWN`` is the table of the rest."""

    OWN: ClassVar[Table] = ()

    def __post_init__(self) -> None:
        check(self, self.OWN)
        self.habituation  # noqa: B018  (validates)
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
