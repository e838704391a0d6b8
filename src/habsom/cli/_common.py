"""Shared pieces of the commands: one-line errors instead of tracebacks, stdout and stderr.

Results (tables, numbers a user may pipe on) go to stdout through :func:`out`; progress,
notes and "wrote ..." lines go to stderr through :data:`console`.

The library names its parameters in its messages (```every_m```, ``ring=0``); the command
line prints them as the flags of the running command (``--every-m``, ``--ring 0``): see
:func:`as_flags`.
"""

from __future__ import annotations

import importlib
import re
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape

from habsom.errors import HabsomError, TimeWarning

__all__ = [
    "LIBRARY_NAMES",
    "Flag",
    "OptionError",
    "as_flags",
    "console",
    "flags",
    "out",
    "user_errors",
]

#: Progress, notes and warnings: stderr.
console = Console(stderr=True)

#: The library's name of a parameter, where the commands give it another one.
LIBRARY_NAMES: Mapping[str, str] = {
    "topics": "topic",
    "max_range": "max_range_m",
    "rate": "rate_hz",
    "every_s": "save_every",
    "spacing_m": "every_m",
    "budget_s": "budget",
}

#: A library parameter's value that a command spells as a boolean flag: the flag's name,
#: and whether it is the flag's on (``--ranges``) or off (``--inputs``) form.
VALUE_FLAGS: Mapping[str, tuple[str, bool]] = {
    "kind='ranges'": ("ranges", True),
    "kind='inputs'": ("ranges", False),
}


class OptionError(HabsomError, ValueError):
    """The command's options do not go together (the message names the flags)."""


@dataclass(frozen=True)
class Flag:
    """How a command spells one parameter.

    Attributes
    ----------
    text : str
        The flag (``--every-m``), or an argument's metavar (``LOG``).
    option : bool
        An option, so that ``name=value`` reads ``--flag value``; an argument has no name.
    on, off : str, optional
        A boolean flag's two forms (``--learn``, ``--no-learn``): ``name=True`` reads ``on``.
    """

    text: str
    option: bool = True
    on: str | None = None
    off: str | None = None


def out(text: str) -> None:
    """Print a result on stdout, as it is (never wrapped, no markup)."""
    typer.echo(text)


def flags(params: Iterable[Any]) -> dict[str, Flag]:
    """Each name a message may use for one of a command's (click) parameters: the
    parameter's own name, the names its visible flags spell, and the library's names of
    :data:`LIBRARY_NAMES`. Hidden parameters (old spellings) are left out."""
    visible = [p for p in params if p.name and not getattr(p, "hidden", False)]
    table: dict[str, Flag] = {}
    spelled: list[tuple[str, Flag]] = []
    for p in visible:
        if p.param_type_name != "option":
            table[p.name] = Flag(getattr(p, "metavar", None) or p.name.upper(), option=False)
            continue
        opts, second = list(p.opts), list(p.secondary_opts)
        text = next((o for o in opts if o.startswith("--")), opts[0])
        boolean = bool(getattr(p, "is_flag", False))
        flag = Flag(text, on=opts[0] if boolean else None, off=(second or [None])[0])
        table[p.name] = flag
        spelled += [(o.lstrip("-").replace("-", "_"), flag) for o in (*opts, *second)]
    for name, flag in spelled:
        table.setdefault(name, flag)
    for lib, cli in LIBRARY_NAMES.items():
        if cli in table:
            table.setdefault(lib, table[cli])
    return table


def as_flags(message: str, table: Mapping[str, Flag]) -> str:
    """``message`` with each parameter it names as ```name``` or ``name=`` written as its
    flag in ``table`` (see :func:`flags`); names not in ``table`` stay as they are.

    Examples
    --------
    >>> table = {"every_m": Flag("--every-m"), "ring": Flag("--ring")}
    >>> as_flags("`every_m` needs odometry; ring=0 is too few; every_k=0 too", table)
    '--every-m needs odometry; --ring 0 is too few; every_k=0 too'
    """
    for value, (name, on) in VALUE_FLAGS.items():
        flag = table.get(name)
        spelled = None if flag is None else flag.on if on else flag.off
        if spelled is not None:
            message = message.replace(value, spelled)
    if not table:
        return message
    names = "|".join(sorted(map(re.escape, table), key=len, reverse=True))

    def one(m: re.Match[str]) -> str:
        if m["quoted"]:
            return table[m["quoted"]].text
        flag, value = table[m["given"]], m["value"]
        if not flag.option:
            return m[0]
        if flag.on is not None and value in ("True", "False"):
            return (flag.on if value == "True" else flag.off) or m[0]
        return f"{flag.text} {value}"

    pattern = rf"`(?P<quoted>{names})`|(?<![\w./\\-])(?P<given>{names})=(?P<value>[^\s,;)]*)"
    return re.sub(pattern, one, message)


def _command_params() -> list[Any]:
    """The parameters of the command now running: typer runs on click, or on its own copy
    of click (``typer._click``) in recent versions; either keeps a stack of contexts."""
    for module in ("typer._click.globals", "click.globals"):
        try:
            ctx = importlib.import_module(module).get_current_context(silent=True)
        except ImportError:
            continue
        if ctx is not None:
            return list(ctx.command.params)
    return []


def _say(exc: BaseException) -> None:
    text = str(exc)
    if isinstance(exc, HabsomError):
        text = as_flags(text, flags(_command_params()))
    console.print(f"[bold red]error:[/] {escape(text)}", highlight=False, soft_wrap=True)


def _shown_warnings(previous: Callable[..., None]) -> Callable[..., None]:
    """A ``warnings.showwarning`` that says a log's broken times
    (:class:`~habsom.errors.TimeWarning`) as one ``warning: ...`` line and passes any other
    warning to ``previous`` (Python's display, or a caller's record of them)."""

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: Any = None,
        line: str | None = None,
    ) -> None:
        if not issubclass(category, TimeWarning):
            previous(message, category, filename, lineno, file, line)
            return
        text = as_flags(str(message), flags(_command_params()))
        console.print(f"[yellow]warning:[/] {escape(text)}", highlight=False, soft_wrap=True)

    return show


def _third_party(exc: ModuleNotFoundError) -> bool:
    return bool(exc.name) and str(exc.name).partition(".")[0] != "habsom"


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn habsom's own errors (:class:`~habsom.errors.HabsomError`, the missing optional
    dependency included) and file errors into one ``error: ...`` line and exit code 2.

    Anything else is a bug and keeps its traceback; only a third-party module that is not
    installed (an optional dependency imported where habsom does not check for it) is reported
    in one line too. A log's broken times are said as one ``warning: ...`` line each.
    """
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _shown_warnings(warnings.showwarning)
            yield
    except (HabsomError, OSError) as exc:
        _say(exc)
        raise typer.Exit(2) from None
    except ModuleNotFoundError as exc:
        if not _third_party(exc):
            raise
        _say(ImportError(f"{exc} (an optional dependency of habsom is not installed)"))
        raise typer.Exit(2) from None
