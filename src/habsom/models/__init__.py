"""Novelty models behind one protocol (:class:`~habsom.core.protocol.NoveltyModel`)."""

from __future__ import annotations

from habsom.core.protocol import NOVELTY_READOUTS, NoveltyModel, NoveltyReadout, Trace

__all__ = ["NOVELTY_READOUTS", "NoveltyModel", "NoveltyReadout", "Trace"]
