"""Novelty models behind one protocol (:class:`~habsom.models.base.NoveltyModel`)."""

from __future__ import annotations

from habsom.models.base import NOVELTY_READOUTS, NoveltyModel, NoveltyReadout, Trace

__all__ = ["NOVELTY_READOUTS", "NoveltyModel", "NoveltyReadout", "Trace"]
