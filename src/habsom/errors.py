"""Exceptions raised by habsom.

Every error habsom raises on purpose derives from :class:`HabsomError`, so a caller (the CLI
included) can catch the project's own errors apart from bugs. Those about bad values are also
``ValueError``\\ s, so code written against plain ``ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "HabsomError",
    "InputError",
    "ModelNotAvailableError",
    "ParameterError",
    "StateFileError",
]


class HabsomError(Exception):
    """Base class of every error habsom raises on purpose."""


class InputError(HabsomError, ValueError):
    """An input scan or batch is malformed: wrong shape, non-numeric, NaN, infinite or so
    large that the model's arithmetic would overflow."""


class StateFileError(HabsomError, ValueError):
    """A state file cannot be read: missing, truncated, corrupt, wrong version or hostile."""


class ModelNotAvailableError(HabsomError, ValueError):
    """A model name that the registry does not know, or whose module cannot be imported."""


class ParameterError(HabsomError, ValueError):
    """A hyper-parameter of a model is of the wrong type or outside its range."""
