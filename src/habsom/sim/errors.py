"""Exceptions of the simulator. Each is a ``ValueError``, so callers may catch either."""

from __future__ import annotations

from habsom.errors import HabsomError

__all__ = ["EnvironmentFileError", "SimulationParameterError"]


class EnvironmentFileError(HabsomError, ValueError):
    """An environment cannot be loaded: unknown name, unreadable or malformed TOML."""


class SimulationParameterError(HabsomError, ValueError):
    """A parameter of a sensor, the robot or a trial is out of its valid range."""
