"""Exceptions raised by habsom. Each is a ``ValueError``, so callers may catch either."""

from __future__ import annotations

__all__ = ["InputError", "StateFileError"]


class InputError(ValueError):
    """An input scan or batch is malformed: wrong shape, non-numeric, NaN or infinite."""


class StateFileError(ValueError):
    """A state file cannot be read: missing, truncated, corrupt, wrong version or hostile."""
