"""Write a file whole or not at all: a temporary file beside it, then one rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "check_target"]


def check_target(target: str | os.PathLike[str]) -> Path:
    """``target`` as a path, or a ``FileNotFoundError`` naming it if its folder is missing.

    Commands call this for every output before they start work, so that a bad output path
    fails at once rather than after other outputs are written.
    """
    t = Path(target)
    folder = t.parent
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {t}: the folder {folder} does not exist")
    if t.is_dir():
        raise IsADirectoryError(f"cannot write {t}: it is a folder")
    return t


@contextmanager
def atomic_path(target: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path beside ``target`` (same suffix) that replaces it on success.

    On any error the temporary file is removed and ``target`` is untouched. Before the
    rename the new file is flushed to disk, so a crash leaves the old file or the new one,
    never half of one; it gets the permissions a plain ``open`` would give it (``0o666``
    less the umask).
    """
    t = check_target(target)
    fd, tmp = tempfile.mkstemp(prefix=f".{t.name}.", suffix=f".tmp{t.suffix}", dir=t.parent)
    os.close(fd)
    path = Path(tmp)
    try:
        yield path
        with path.open("rb") as fh:
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        path.chmod(0o666 & ~umask)
        path.replace(t)
    except BaseException:
        path.unlink(missing_ok=True)
        raise
