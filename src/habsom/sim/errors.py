"""Exceptions of the simulator. Each is a ``ValueError``, so callers may catch either."""

from __future__ import annotations

__all__ = ["EnvironmentFileError", "SimulationParameterError"]


class EnvironmentFileError(ValueError):
    """An environment cannot be loaded: unknown name, unreadable or malformed TOML."""


class SimulationParameterError(ValueError):
    """A parameter of a sensor, the robot or a trial is out of its valid range."""
