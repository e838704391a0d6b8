"""Exceptions raised by habsom.

Every error habsom raises on purpose derives from :class:`HabsomError`, so a caller (the CLI
included) can catch the project's own errors apart from bugs. Those about bad values are also
``ValueError``\\ s, so code written against plain ``ValueError`` keeps working; a missing
optional dependency is also an ``ImportError``.

A message names a parameter by its Python name, in backquotes (```every_m```) or as
``name=value`` (``every_m=-1.0``), never by a command-line flag; the command line shows
those names as its own flags (``--every-m``).

Each package with errors of its own derives them from these: ``OutputError``
(``habsom._atomic``), ``TransportError`` (``habsom.transports``), ``MessageError``
(``habsom.live``), ``FleetError`` (``habsom.fleet``), ``EnvironmentFileError`` and
``SimulationParameterError`` (``habsom.sim``), ``EvaluationError`` (``habsom.evaluation``),
``ExperimentError`` (``habsom.experiments``) and ``FigureError`` (``habsom.viz``).
"""

from __future__ import annotations

__all__ = [
    "CapacityError",
    "HabsomError",
    "InputError",
    "MissingExtraError",
    "ModelNotAvailableError",
    "ParameterError",
    "StateFileError",
    "TimeWarning",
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
    """A parameter (of a model, a reader, a run) is of the wrong type or outside its range."""


class CapacityError(ParameterError):
    """Parameters that size a model's arrays (a map's size, a capacity, an input length) ask
    for more memory than this machine can give; nothing has been allocated."""


class MissingExtraError(HabsomError, ImportError):
    """An optional dependency is not installed; the message names the extra that brings it.

    Examples
    --------
    >>> err = MissingExtraError.of("plot", "figures need matplotlib")
    >>> str(err)
    "figures need matplotlib: pip install 'habsom[plot]'"
    >>> isinstance(err, ImportError)
    True
    """

    @classmethod
    def of(cls, extra: str, what: str) -> MissingExtraError:
        """The error for ``what`` (which says what needs which package), with the
        ``pip install 'habsom[extra]'`` line that cures it."""
        return cls(f"{what}: pip install 'habsom[{extra}]'")


class TimeWarning(UserWarning):
    """A log's times are broken: they wrap, run backwards, stand still or are not numbers.

    Issued once per kind and log (:mod:`habsom.io.times`); the log is read all the same."""
