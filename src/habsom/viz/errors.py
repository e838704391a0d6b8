"""Errors of the figures: data a picture cannot be drawn from."""

from __future__ import annotations

from habsom.errors import HabsomError

__all__ = ["FigureError"]


class FigureError(HabsomError, ValueError):
    """A figure cannot be drawn from what it was given (a model without a map picture, a scan
    outside the trial, arrays of the wrong shape)."""
