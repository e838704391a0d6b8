"""Hyper-parameters declared once, as a table (scikit-learn's ``_parameter_constraints``).

Each model declares its parameters as a tuple of :class:`Param`, each with the values it
accepts (:class:`Interval`, :class:`Options`, ``None``). One table drives:

- validation (:func:`check`, called by the model's parameter dataclass; the error names the
  parameter and what it accepts);
- the command line (:func:`parse`: ``--param NAME=VALUE`` read and type-checked against the
  chosen model's table);
- the adapters (which mirror the default model's table);
- the docs' parameter tables (:func:`markdown`, compared with the pages by a test).

Defaults are not declared here: they are the fields of the model's parameter dataclass
(and its constructor's keywords), so each stays declared once.

Examples
--------
>>> rate = Param("eta", "learning rate", (Interval(float, 0, 1),))
>>> rate.accepts()
'a number in [0, 1]'
>>> parse((rate,), "eta=0.5")
('eta', 0.5)
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from habsom.errors import ParameterError

__all__ = [
    "Interval",
    "Options",
    "Param",
    "Table",
    "by_name",
    "check",
    "check_value",
    "markdown",
    "parse",
    "value_of",
]

Closed = Literal["both", "left", "right", "neither"]


def _bound(v: float) -> str:
    """A bound as written in a message: ``2**24`` rather than 16777216."""
    if isinstance(v, int) and v > 1 << 16:
        for k in range(17, 65):
            if v == 1 << k:
                return f"2**{k}"
            if v == (1 << k) - 1:
                return f"2**{k} - 1"
    return f"{v:g}" if isinstance(v, float) else str(v)


@dataclass(frozen=True)
class Interval:
    """Numbers of one kind (``int`` or ``float``) between two optional bounds.

    ``float`` accepts any finite real number (integers too, never ``bool``); ``int`` accepts
    integers only (numpy's too). ``closed`` says which bounds belong to the interval.
    """

    kind: type[int] | type[float]
    low: float | None = None
    high: float | None = None
    closed: Closed = "both"

    def has_type(self, value: Any) -> bool:
        """Whether ``value`` is a number of this interval's kind."""
        if isinstance(value, bool):
            return False
        if self.kind is int:
            return isinstance(value, numbers.Integral)
        return isinstance(value, numbers.Real) and math.isfinite(float(value))

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is of the right kind and within the bounds."""
        if not self.has_type(value):
            return False
        lo_in = self.closed in ("both", "left")
        hi_in = self.closed in ("both", "right")
        if self.low is not None and (value < self.low or (value == self.low and not lo_in)):
            return False
        return not (
            self.high is not None and (value > self.high or (value == self.high and not hi_in))
        )

    def range_text(self) -> str:
        """The bounds, as ``[0, 1]``, ``(0, 1]``, ``at least 1``, ``above 0`` (or empty)."""
        lo_in = self.closed in ("both", "left")
        hi_in = self.closed in ("both", "right")
        if self.low is None and self.high is None:
            return ""
        if self.high is None:
            assert self.low is not None
            return f"{'at least' if lo_in else 'above'} {_bound(self.low)}"
        if self.low is None:
            return f"{'at most' if hi_in else 'below'} {_bound(self.high)}"
        return (
            f"{'[' if lo_in else '('}{_bound(self.low)}, {_bound(self.high)}{']' if hi_in else ')'}"
        )

    def describe(self) -> str:
        """What the interval accepts, in words."""
        what = "an integer" if self.kind is int else "a number"
        r = self.range_text()
        if not r:
            return f"{what}" if self.kind is int else "a finite number"
        return f"{what} {'in ' if r[0] in '[(' else ''}{r}"

    def parse(self, text: str) -> Any:
        """``text`` as a number of this kind (``ValueError`` if it is not one)."""
        return int(text) if self.kind is int else float(text)


@dataclass(frozen=True)
class Options:
    """One of a few strings."""

    values: tuple[str, ...]

    def has_type(self, value: Any) -> bool:
        """Whether ``value`` is a string."""
        return isinstance(value, str)

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is one of the options."""
        return isinstance(value, str) and value in self.values

    def describe(self) -> str:
        """The options, in words."""
        quoted = [repr(v) for v in self.values]
        return quoted[0] if len(quoted) == 1 else f"one of {', '.join(quoted)}"

    def parse(self, text: str) -> Any:
        """``text`` itself when it is one of the options."""
        if text not in self.values:
            raise ValueError(text)
        return text


Constraint = Interval | Options | None


@dataclass(frozen=True)
class Param:
    """One hyper-parameter: its name, what it means, and the values it accepts.

    Parameters
    ----------
    name : str
        The keyword of the model's constructor.
    doc : str
        One line: what it is (the docs' table and the CLI's help show it).
    accepted : tuple of Interval, Options or None
        The value must satisfy one of them (``None``: the value ``None``).
    fixed : bool, default=False
        Set when the model is made only (a map's size): ``with_params`` does not change it.
    """

    name: str
    doc: str
    accepted: tuple[Constraint, ...]
    fixed: bool = False

    def ok(self, value: Any) -> bool:
        """Whether ``value`` is accepted."""
        return any(value is None if c is None else c.contains(value) for c in self.accepted)

    def accepts(self) -> str:
        """What the parameter accepts, in words (the error messages say it)."""
        parts = ["None" if c is None else c.describe() for c in self.accepted]
        return " or ".join(parts)

    def message(self, value: Any) -> str:
        """Why ``value`` is refused: the parameter, the value and what is accepted."""
        for c in self.accepted:
            if isinstance(c, Interval) and c.has_type(value) and c.range_text():
                others = [x for x in self.accepted if x is not c]
                tail = "".join(f" or be {'None' if x is None else x.describe()}" for x in others)
                r = c.range_text()
                verb = "lie in " if r[0] in "[(" else "be "
                return f"{self.name}={value!r} must {verb}{r}{tail}"
        return f"{self.name}={value!r} must be {self.accepts()}"

    def parse(self, text: str) -> Any:
        """A command-line value as the first kind it reads as (``ParameterError`` if none)."""
        for c in self.accepted:
            if c is None:
                if text.lower() == "none":
                    return None
                continue
            try:
                value = c.parse(text)
            except ValueError:
                continue
            if c.contains(value):
                return value
            raise ParameterError(self.message(value))
        raise ParameterError(f"{self.name}={text!r} must be {self.accepts()}")


Table = tuple[Param, ...]


def check_value(param: Param, value: Any) -> None:
    """Raise :class:`~habsom.errors.ParameterError` unless ``param`` accepts ``value``."""
    if not param.ok(value):
        raise ParameterError(param.message(value))


def value_of(mapping: Mapping[str, Any], param: Param) -> Any:
    """``mapping[param.name]`` when ``param`` accepts it (a missing entry reads as ``None``);
    else :class:`~habsom.errors.ParameterError` naming it (a state file's metadata is read so).

    Examples
    --------
    >>> dim = Param("dim", "input length", (Interval(int, 1, 2**20),))
    >>> value_of({"dim": 16}, dim)
    16
    >>> value_of({"dim": 0}, dim)
    Traceback (most recent call last):
    ...
    habsom.errors.ParameterError: dim=0 must lie in [1, 2**20]
    """
    value = mapping.get(param.name)
    check_value(param, value)
    return value


def check(obj: Any, table: Iterable[Param], *, optional: Collection[str] = ()) -> None:
    """Check each parameter of ``table`` on ``obj`` (its attribute of the same name); those
    named in ``optional`` may also be ``None`` (not given)."""
    for p in table:
        value = getattr(obj, p.name)
        if not (value is None and p.name in optional):
            check_value(p, value)


def by_name(table: Iterable[Param]) -> dict[str, Param]:
    """The table as a dict by parameter name."""
    return {p.name: p for p in table}


def parse(table: Iterable[Param], item: str) -> tuple[str, Any]:
    """One ``NAME=VALUE`` item read against ``table``: the name and the typed value.

    Raises
    ------
    ParameterError
        No ``=``, a name the table does not have, or a value it does not accept.
    """
    name, sep, text = item.partition("=")
    name = name.strip().replace("-", "_")
    known = by_name(table)
    if not sep or not name:
        raise ParameterError(f"{item!r} must read NAME=VALUE")
    if name not in known:
        raise ParameterError(
            f"unknown parameter {name!r}; this model's parameters: {', '.join(known)}"
        )
    return name, known[name].parse(text.strip())


def markdown(table: Sequence[Param], default: Mapping[str, Any]) -> str:
    """The table as a Markdown table: parameter, default, accepted values, meaning."""

    def show(v: Any) -> str:
        if isinstance(v, float):
            text = f"{v:.6g}"
            return text if any(c in text for c in ".en") else text + ".0"
        return repr(v) if isinstance(v, str) else str(v)

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    lines = ["| parameter | default | accepts | meaning |", "|---|---|---|---|"]
    for p in table:
        d = show(default[p.name]) if p.name in default else ""
        lines.append(f"| `{p.name}` | `{d}` | {cell(p.accepts())} | {cell(p.doc)} |")
    return "\n".join(lines) + "\n"
