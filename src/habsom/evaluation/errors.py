"""Errors of the benchmark: a scenario or detector that cannot run here is skipped, not fatal."""

from __future__ import annotations

from habsom.errors import HabsomError

__all__ = ["DetectorUnavailableError", "EvaluationError", "ScenarioUnavailableError"]


class EvaluationError(HabsomError, ValueError):
    """Base of the benchmark's errors: a bad option, scenario or detector name, or data that
    do not fit (a ``ValueError`` too, as every habsom error about a bad value)."""


class ScenarioUnavailableError(EvaluationError):
    """A scenario's data cannot be had here (a missing file or reader); it is skipped."""


class DetectorUnavailableError(EvaluationError):
    """A detector's library is not installed or lacks a piece; it is skipped with the reason."""
