"""Progress of long work, the same in every command: a bar on a terminal (rich, on stderr),
and, where stderr is not a terminal (a log file, CI, a pipe), a line every
:data:`LINE_EVERY_S` seconds, so that minutes of work never pass without a word."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from rich.progress import Progress, TaskID

from habsom.cli._common import console

__all__ = ["LINE_EVERY_S", "Shown", "shown"]

#: Seconds between two progress lines where there is no terminal to draw a bar on.
LINE_EVERY_S = 5.0


class Shown:
    """Tasks (``"scoring"``, ``"logs"``, ...) and how far each has got; see :func:`shown`."""

    def __init__(
        self,
        *columns: Any,
        every_s: float = LINE_EVERY_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.bar = Progress(*columns, console=console, transient=True)
        self.every_s, self.clock = every_s, clock
        self._tasks: dict[str, TaskID] = {}
        self._last = clock()

    def update(self, what: str, done: int, total: int | None, note: str = "") -> None:
        """``what`` has done ``done`` of ``total`` (``note``: what it did last)."""
        if console.is_terminal:
            if not self.bar.live.is_started:
                self.bar.start()
            if what not in self._tasks:
                self._tasks[what] = self.bar.add_task(what, total=total)
            label = f"{what}: {note}" if note else what
            self.bar.update(self._tasks[what], completed=done, total=total, description=label)
            return
        now = self.clock()
        if total and done >= total:  # finished: the command's own summary follows
            return
        if now - self._last >= self.every_s:
            self._last = now
            of = f" of {total}" if total else ""
            console.print(f"{what}: {done}{of}" + (f" ({note})" if note else ""), highlight=False)

    def step(self, what: str) -> Callable[[int, int], None]:
        """A ``progress(done, total)`` callback for the library, reporting as ``what``."""
        return lambda done, total: self.update(what, done, total)

    def stop(self) -> None:
        """Take the bar away (the lines stay)."""
        if self.bar.live.is_started:
            self.bar.stop()


@contextmanager
def shown(*columns: Any) -> Iterator[Shown]:
    """A :class:`Shown` for the work inside the block, its bar gone at the end."""
    s = Shown(*columns)
    try:
        yield s
    finally:
        s.stop()
