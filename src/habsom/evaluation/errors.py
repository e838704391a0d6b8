"""Errors of the benchmark: a scenario or detector that cannot run here is skipped, not fatal."""

from __future__ import annotations

__all__ = ["DetectorUnavailableError", "EvaluationError", "ScenarioUnavailableError"]


class EvaluationError(ValueError):
    """Base of the benchmark's errors (a ``ValueError``, as every habsom error)."""


class ScenarioUnavailableError(EvaluationError):
    """A scenario's data cannot be had here (a missing file or reader); it is skipped."""


class DetectorUnavailableError(EvaluationError):
    """A detector's library is not installed or lacks a piece; it is skipped with the reason."""
