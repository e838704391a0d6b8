"""What habsom reads: regular files and bag folders; a stream only where the user names one.

A path that is a FIFO, a device or a socket never ends or cannot be read twice (the format is
sniffed from the first bytes, then the file is read), so :func:`check_input` refuses it with
a one-line error before anything is opened. A user who means a stream says so: ``-`` (the
standard input) or a named stream with ``stream=True`` (``habsom score --stream``).
:func:`input_path` then reads the stream once, up to :data:`STREAM_LIMIT` bytes, into a
private temporary file, which is sniffed and read like any log and removed afterwards.
"""

from __future__ import annotations

import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from habsom.errors import InputError

__all__ = ["STDIN", "STREAM_LIMIT", "check_input", "input_path", "is_stream"]

#: The name of the standard input as a log.
STDIN = "-"
#: Most bytes read from a stream (``-`` or ``stream=True``) before it is refused as endless.
STREAM_LIMIT = 256 * 1024 * 1024
_CHUNK = 1024 * 1024


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def is_stream(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is ``-`` or names something that is not a regular file or a folder."""
    if os.fspath(path) == STDIN:
        return True
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def check_input(path: str | os.PathLike[str]) -> Path:
    """``path`` as a :class:`~pathlib.Path`, once it is known to be a regular file or a folder.

    Nothing is opened: a FIFO, a device or a socket is refused from its ``stat`` alone.

    Raises
    ------
    InputError
        ``path`` does not exist, or is a stream (a FIFO, a device, a socket, ``-``).
    """
    p = Path(path)
    if os.fspath(path) == STDIN:
        raise InputError(
            "-: the standard input is a stream, not a file (`habsom score -` reads it; "
            "habsom.io.files.input_path in Python)"
        )
    try:
        mode = p.stat().st_mode
    except FileNotFoundError:
        raise InputError(f"{p}: no such file or directory") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return p
    raise InputError(
        f"{p}: {_kind(mode)}, not a regular file; name a stream explicitly to read it once "
        "(`habsom score --stream`, or `-` for the standard input)"
    )


@contextmanager
def input_path(
    path: str | os.PathLike[str], *, stream: bool = False, limit: int = STREAM_LIMIT
) -> Iterator[Path]:
    """The path to read ``path`` from: itself for a file or a folder; for ``-`` or (with
    ``stream=True``) a FIFO or a device, a temporary copy of what it gave, read once.

    Parameters
    ----------
    path : path-like
        A log, ``-`` for the standard input, or (with ``stream``) a stream.
    stream : bool, default=False
        The user named ``path`` as a stream: read it once. Without it a stream is refused
        (see :func:`check_input`).
    limit : int
        Most bytes read from a stream.

    Raises
    ------
    InputError
        A stream not named as one, or one that gives more than ``limit`` bytes.
    """
    if os.fspath(path) != STDIN and not (stream and is_stream(path)):
        yield check_input(path)
        return
    folder = Path(tempfile.mkdtemp(prefix="habsom-stream-"))
    try:
        name = "stdin" if os.fspath(path) == STDIN else Path(path).name or "stream"
        copy = folder / name
        if os.fspath(path) == STDIN:
            _spool(sys.stdin.buffer, copy, limit, "the standard input")
        else:
            try:
                with open(path, "rb", buffering=0) as src:
                    _spool(src, copy, limit, os.fspath(path))
            except OSError as exc:
                raise InputError(f"{path}: cannot read ({exc.strerror})") from None
        yield copy
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _spool(src: IO[bytes], dst: Path, limit: int, shown: str) -> None:
    got = 0
    with dst.open("wb") as out:
        while True:
            chunk = src.read(min(_CHUNK, limit + 1 - got))
            if not chunk:
                break
            got += len(chunk)
            if got > limit:
                raise InputError(
                    f"{shown}: the stream gave more than {limit} bytes "
                    "(habsom.io.files.STREAM_LIMIT); write it to a file and score that"
                )
            out.write(chunk)
    if got == 0:
        raise InputError(f"{shown}: the stream was empty")
