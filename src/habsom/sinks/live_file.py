"""A file a live run writes as results come, that replaces its target only whole.

A live output (``habsom live --out x.csv``, ``--record x.mcap``) is written to a temporary
file beside its target (:func:`habsom._atomic.atomic_path`), never to the target itself.
The target is replaced, atomically, by a copy of what was written so far at each
:meth:`LiveFile.checkpoint` (the run's state saves: every ``--save-every`` seconds) and by
the file itself at :meth:`LiveFile.commit` (the end of the run). So the target always holds
the last whole output: the one before the run until the first checkpoint (a run refused at
start, or killed before, leaves it byte for byte), then the last checkpoint's (a killed run).
A run that fails before its first result :meth:`LiveFile.discard` s its file: the target is
left as it was.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import IO, Literal

from habsom._atomic import atomic_path, check_target

__all__ = ["LiveFile"]


class LiveFile:
    """The temporary file of one live output and the target it replaces (see the module).

    Parameters
    ----------
    target : path-like
        Checked at once (:func:`habsom._atomic.check_target`); nothing is created before
        :meth:`open`.
    mode : {"w", "wb"}
        Text (UTF-8, no newline translation) or bytes.
    """

    def __init__(self, target: str | os.PathLike[str], mode: Literal["w", "wb"] = "w") -> None:
        self.target: Path = check_target(target)
        self.mode = mode
        self._done: contextlib.AbstractContextManager[Path] | None = None
        self.path: Path | None = None
        self.fh: IO[str] | IO[bytes] | None = None

    def open(self) -> IO[str] | IO[bytes]:
        """Create the temporary file and open it for writing (the target is untouched)."""
        if self.fh is not None:
            return self.fh
        done = atomic_path(self.target)
        self.path = done.__enter__()
        self._done = done
        if self.mode == "wb":
            self.fh = self.path.open("wb")
        else:
            self.fh = self.path.open("w", encoding="utf-8", newline="")
        return self.fh

    def checkpoint(self) -> None:
        """Replace the target by a copy of what was written so far (atomically)."""
        if self.fh is None or self.path is None:
            return
        self.fh.flush()
        with atomic_path(self.target) as snapshot:
            shutil.copyfile(self.path, snapshot)

    def commit(self) -> None:
        """Close the file and rename it over the target; idempotent."""
        self._end(None)

    def discard(self) -> None:
        """Close the file and remove it; the target keeps what it had; idempotent."""
        self._end(RuntimeError("discarded"))

    def _end(self, exc: BaseException | None) -> None:
        fh, done = self.fh, self._done
        self.fh, self._done = None, None
        if fh is None or done is None:
            return
        try:
            fh.close()
        except BaseException as err:  # a last flush that failed: the target stays as it was
            done.__exit__(type(err), err, None)
            if exc is None:
                raise
            return
        if exc is None:
            done.__exit__(None, None, None)
        else:
            done.__exit__(type(exc), exc, None)
