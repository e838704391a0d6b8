"""The output policy: every file habsom writes is checked first, then written whole or not at all.

A command calls :func:`check_outputs` with all its outputs (and its inputs) before any work,
so a bad output path fails at once, before anything is read, computed or written:

- an output must not be one of the inputs, nor inside an input folder, nor another output
  (compared after following symbolic links, and by device and inode);
- an existing output must be a regular file that may be written (a read-only file is
  refused, also for root); a folder, a device, a FIFO or a socket is refused, so
  ``--save /dev/null`` never replaces ``/dev/null``;
- its folder must exist and take a new file (tried, not guessed from permission bits).

:func:`atomic_path` then writes each output to a temporary file beside it, fsyncs it, gives
it the target's permissions (a new file: ``0o666`` less the umask) and renames it over the
target, so a crash leaves the old file or the new one, never half of one. A symbolic link
has its target written; the link stays. Temporary files are named
``.NAME.PID-RANDOM-SEAL.habsom-tmp`` (plus the target's suffix), ``SEAL`` a keyed hash of
the rest of the name; where that would pass the folder's limit on a name's length (255
bytes), ``NAME`` is replaced by a hash of it. A run that was killed leaves one behind, and
the next write into that folder removes those whose process is gone, whose seal is right
and which belong to the user running it (a process cleans one folder at most once a
second, so that writing thousands of files into it stays linear): a file that merely
looks like a temporary is kept. A target whose own name passes the limit is refused by :func:`check_target`.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import secrets
import stat
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from habsom.errors import HabsomError

__all__ = [
    "FIGURE_SUFFIXES",
    "OutputError",
    "atomic_path",
    "check_outputs",
    "check_target",
    "clean_stale",
    "figure_path",
]

#: Picture formats habsom draws (matplotlib's, by suffix); a name without one gets ``.png``.
FIGURE_SUFFIXES = (
    ".png",
    ".pdf",
    ".svg",
    ".svgz",
    ".eps",
    ".ps",
    ".jpg",
    ".jpeg",
    ".tif",
    ".tiff",
    ".webp",
)

_TAG = "habsom-tmp"
_STALE = re.compile(
    r"^(?P<body>\.(?P<name>.+)\.(?P<pid>\d+)-[0-9a-f]{8})-(?P<seal>[0-9a-f]{8})\."
    + _TAG
    + r"(?P<suffix>\.[^/]*)?$"
)
#: Key of a temporary name's seal (not a secret: it tells habsom's names from look-alikes).
_SEAL_KEY = b"habsom atomic temporary"
#: Longest name (bytes) where the folder does not say.
_NAME_MAX = 255
#: Longest target suffix a temporary keeps (a writer may choose its format by it).
_SUFFIX_MAX = 32

PathLike = str | os.PathLike[str]


class OutputError(HabsomError, ValueError):
    """An output path that habsom refuses to write (it would lose or damage data)."""


def _real(path: Path) -> Path:
    return Path(os.path.realpath(path))


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_target(target: PathLike) -> Path:
    """Check one output path; return the path that will be written (a link's target).

    Raises
    ------
    OutputError
        The target is a folder, a device, a FIFO, a socket or a read-only file.
    FileNotFoundError
        Its folder does not exist.
    PermissionError
        Its folder does not take a new file.
    """
    t = Path(target)
    real = _real(t)
    shown = str(t) if real == t.absolute() else f"{t} (-> {real})"
    size, limit = len(os.fsencode(real.name)), _name_max(real.parent)
    if size > limit:
        raise OutputError(
            f"cannot write {shown}: its name is {size} bytes, over the {limit} bytes a file"
            " name may have here"
        )
    try:
        st = real.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot write {shown}: {exc.strerror}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"cannot write {shown}: it is a folder")
        if not stat.S_ISREG(st.st_mode):
            what = (
                "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a FIFO"
                if stat.S_ISFIFO(st.st_mode)
                else "a socket"
                if stat.S_ISSOCK(st.st_mode)
                else "not a regular file"
            )
            raise OutputError(f"cannot write {shown}: it is {what}, not a regular file")
        if not st.st_mode & 0o222 or not os.access(real, os.W_OK):
            raise OutputError(f"cannot write {shown}: the file is read-only")
    folder = real.parent
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {t}: the folder {folder} does not exist")
    try:
        probe = _temp_name(real)
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        raise PermissionError(
            f"cannot write {t}: the folder {folder} takes no new file ({exc.strerror})"
        ) from None
    os.close(fd)
    probe.unlink()
    return real


def check_outputs(
    outputs: Iterable[PathLike | None], *, inputs: Iterable[PathLike | None] = ()
) -> list[Path]:
    """Check every output of a command before it starts work (see the module docstring).

    Parameters
    ----------
    outputs : iterable of path-like or None
        The files the command will write (``None`` entries, options not given, are skipped).
    inputs : iterable of path-like or None
        The files or folders it reads; no output may be one of them or lie inside one.

    Returns
    -------
    list of Path
        The paths that will be written (symbolic links followed), in the order given.

    Raises
    ------
    OutputError
        An output is an input, another output, or not a writable regular file.
    """
    ins = [Path(p) for p in inputs if p is not None]
    outs = [Path(p) for p in outputs if p is not None]
    written: list[Path] = []
    for out in outs:
        real = _real(out)
        for src in ins:
            rsrc = _real(src)
            if real == rsrc or _same_file(real, rsrc):
                raise OutputError(f"{out} is also an input: writing it would destroy the input")
            if rsrc.is_dir() and rsrc in real.parents:
                raise OutputError(f"{out} lies inside the input folder {src}")
        for prev_out, prev in zip(outs, written, strict=False):
            if real == prev or _same_file(real, prev):
                raise OutputError(f"{out} is given twice as an output (also as {prev_out})")
        written.append(check_target(out))
    return written


def figure_path(path: PathLike) -> Path:
    """The file a figure given as ``path`` is written to: ``.png`` added where it has no suffix.

    Raises
    ------
    OutputError
        ``path`` is a folder, or its suffix is not a picture format.
    """
    p = Path(path)
    if p.is_dir():
        raise OutputError(f"cannot write the figure {p}: it is a folder")
    if not p.suffix:
        return Path(f"{p}.png")
    if p.suffix.lower() not in FIGURE_SUFFIXES:
        raise OutputError(
            f"cannot write the figure {p}: {p.suffix!r} is not a picture format "
            f"({', '.join(FIGURE_SUFFIXES)})"
        )
    return p


def _name_max(folder: Path) -> int:
    """The longest file name (bytes) ``folder`` takes (255 where it does not say)."""
    try:
        n = os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):
        return _NAME_MAX
    return n if n > 0 else _NAME_MAX


def _seal(body: str, suffix: str) -> str:
    return hashlib.blake2b(os.fsencode(body + suffix), key=_SEAL_KEY, digest_size=4).hexdigest()


def _temp_name(real: Path, pid: int | None = None) -> Path:
    """A fresh temporary name beside ``real`` for process ``pid`` (default: this one; module
    docstring): within the folder's limit on a name's length, the target's name hashed where
    it would not fit whole."""
    pid, rand = os.getpid() if pid is None else pid, secrets.token_hex(4)
    suffix = real.suffix if len(os.fsencode(real.suffix)) <= _SUFFIX_MAX else ""

    def name(stem: str) -> str:
        body = f".{stem}.{pid}-{rand}"
        return f"{body}-{_seal(body, suffix)}.{_TAG}{suffix}"

    full = name(real.name)
    if len(os.fsencode(full)) <= _name_max(real.parent):
        return real.with_name(full)
    digest = hashlib.blake2b(os.fsencode(real.name), digest_size=8).hexdigest()
    return real.with_name(name(digest))


def _ours(entry: os.DirEntry[str]) -> bool:
    """Whether ``entry`` is a temporary that a habsom run of this user left and whose run
    is gone: its name's seal right, a regular file of ours, its process not running."""
    m = _STALE.match(entry.name)
    if m is None or m["seal"] != _seal(m["body"], m["suffix"] or ""):
        return False
    try:
        st = entry.stat(follow_symlinks=False)
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode) or st.st_uid != os.geteuid():
        return False
    return not _alive(int(m["pid"]))


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OverflowError:
        return False
    return True


def clean_stale(folder: PathLike) -> list[Path]:
    """Remove temporary files that killed habsom runs of this user left in ``folder``
    (those whose name's seal is right; module docstring); return them."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if _ours(entry):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


#: Least seconds between two clean-ups of one folder by one process before a write: a run
#: that writes thousands of files into one folder (a fleet's results) would otherwise scan
#: the whole folder at every write (quadratic in its size).
_CLEAN_EVERY_S = 1.0
_cleaned: dict[Path, float] = {}  # folder -> when this process last cleaned it


def _clean_before_write(folder: Path) -> None:
    now = time.monotonic()
    last = _cleaned.get(folder)
    if last is not None and now - last < _CLEAN_EVERY_S:
        return
    if len(_cleaned) >= 1024:  # a process that writes into many folders: forget them all
        _cleaned.clear()
    clean_stale(folder)
    _cleaned[folder] = time.monotonic()


@contextmanager
def atomic_path(target: PathLike) -> Iterator[Path]:
    """A temporary path beside ``target`` (same suffix) that replaces it on success.

    ``target`` is checked with :func:`check_target` first; a symbolic link has its target
    replaced. On any error the temporary file is removed and ``target`` is untouched. Before
    the rename the new file is flushed to disk and given the target's permissions (a new
    file: ``0o666`` less the umask) and, where the process may, its owner.
    """
    real = check_target(target)
    _clean_before_write(real.parent)
    try:
        old: os.stat_result | None = real.stat()
    except FileNotFoundError:
        old = None
    path = _temp_name(real)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    os.close(fd)
    try:
        yield path
        with path.open("rb") as fh:
            os.fsync(fh.fileno())
        if old is not None:
            path.chmod(stat.S_IMODE(old.st_mode))
            if (old.st_uid, old.st_gid) != (os.geteuid(), os.getegid()):
                with contextlib.suppress(OSError):
                    os.chown(path, old.st_uid, old.st_gid)
        else:
            umask = os.umask(0)
            os.umask(umask)
            path.chmod(0o666 & ~umask)
        path.replace(real)
        with contextlib.suppress(OSError):  # make the rename itself durable
            dfd = os.open(real.parent, os.O_RDONLY)
            try:
                os.fsync(dfd)
            finally:
                os.close(dfd)
    except BaseException:
        path.unlink(missing_ok=True)
        raise
