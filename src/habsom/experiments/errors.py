"""Errors of the paper's reproduction: an unknown variant or trial, variants that cannot be
combined, a trial's arrays that do not match."""

from __future__ import annotations

from habsom.errors import HabsomError

__all__ = ["ExperimentError"]


class ExperimentError(HabsomError, ValueError):
    """A variant, trial or seed count the reproduction cannot run."""
