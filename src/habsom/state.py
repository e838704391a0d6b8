"""State files: a model saved to one ``.npz`` file, versioned, model-tagged, without pickle.

Format ``habsom-state`` version 2 is a NumPy ``.npz`` (zip) archive, every member stored
uncompressed, holding ``meta.npy`` and one ``<name>.npy`` per array of the model's state:

``meta``
    uint8: UTF-8 JSON ``{"format": "habsom-state", "version": 2, "model": <registry name>,
    "arrays": {<name>: {"dtype": ..., "shape": [...]}}, "habsom_version": ..., **state}``
    where ``state`` is the model's :meth:`~habsom.core.protocol.NoveltyModel.state_meta`
    (for the SOM: ``rows``, ``cols``, ``dim``, ``n_learned``, ``params``, ``scale``,
    ``scale_count`` and, for a range readout, ``residual_count``).
``<name>``
    each array of the model's :meth:`~habsom.core.protocol.NoveltyModel.state_arrays` (for the
    SOM: ``weights`` ``(rows, cols, dim)``, ``efficacy`` ``(rows, cols)``, with an
    automatic scale ``scale_ring`` ``(scale_window,)``, and with a range readout's automatic
    scale ``residual_scale`` ``(dim,)`` and ``residual_ring`` ``(scale_window, dim)``; all
    float64). A file written before the range readouts holds none of them and loads as it did.

A place memory (:mod:`habsom.core.place`) may be written beside the model
(``save_state(path, model, place=memory)``): its arrays as ``place__<name>`` members and its
metadata under the key ``"place"``. :func:`load_state` and :func:`read_state` leave that
section out (a file with one loads as the model alone); :func:`load_place` reads it.

Each model is its own codec: this module writes what ``state_arrays``/``state_meta`` give and
hands what it read to the class that the registry names (``from_state``), so a new model
needs no change here. Version 1 (the SOM alone: ``weights``, ``efficacy``, ``meta`` without
``model``) still loads, as a ``"som"`` model.

Reading treats the file as hostile. It never unpickles; refuses compressed members (a
deflate bomb would inflate a small file into gigabytes), members not named in the metadata,
and sizes beyond the declared shapes; reads each array's dtype and shape from its ``.npy``
header *before* allocating anything, and allocates only what the file really holds; then the
model validates shapes, finiteness, parameters and the memory its parameters ask for (a
network's capacity, a map's size), all before it allocates anything of its own, so a file
under 1 MB allocates at most a few megabytes while it is refused. Any problem raises
:class:`~habsom.errors.StateFileError` naming the file. Writing refuses a state holding NaN
or infinite values (it would not load again), then writes to a temporary file in the target's
folder, flushes it to disk and renames it over the target, so a crash leaves either the old
file or the new one, never half of one.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Protocol

import numpy as np

from habsom._atomic import atomic_path
from habsom.core.protocol import NoveltyModel
from habsom.errors import ModelNotAvailableError, StateFileError
from habsom.models.registry import model_class

if TYPE_CHECKING:
    from habsom.core.place import PlaceMemory

__all__ = [
    "FORMAT",
    "PLACE_META",
    "PLACE_PREFIX",
    "VERSION",
    "load_place",
    "load_state",
    "read_place",
    "read_state",
    "save_state",
]

FORMAT = "habsom-state"
VERSION = 2
_READS = (1, 2)
_RESERVED = {"format", "version", "model", "arrays", "habsom_version"}
_META_LIMIT = 1 << 20  # bytes of JSON
_NPY_HEADER = 4096  # generous allowance for a .npy header
_MAX_MEMBERS = 64
_DTYPES = {np.dtype(np.float64), np.dtype(np.int64), np.dtype(np.uint8), np.dtype(np.bool_)}

Fail = Callable[[str], StateFileError]
#: A place memory's section of a state file: its metadata key and its arrays' prefix.
PLACE_META = "place"
PLACE_PREFIX = "place__"


class PlaceSection(Protocol):
    """What :func:`save_state` writes beside a model (a place memory)."""

    def state_arrays(self) -> dict[str, np.ndarray[Any, Any]]: ...

    def state_meta(self) -> dict[str, Any]: ...


def save_state(
    path: str | os.PathLike[str], model: NoveltyModel, *, place: PlaceSection | None = None
) -> None:
    """Write ``model`` to ``path`` atomically (format documented in this module).

    ``place``: a place memory (:class:`~habsom.core.place.PlaceMemory`) written beside the
    model, its arrays as ``place__<name>`` and its metadata under ``"place"``.

    Raises
    ------
    StateFileError
        The state holds NaN or infinite values; nothing is written and an existing file at
        ``path`` is left as it was.
    """
    from habsom import __version__

    target = Path(path)
    arrays = {k: np.ascontiguousarray(v) for k, v in model.state_arrays().items()}
    state = model.state_meta()
    if place is not None:
        if PLACE_META in state or any(k.startswith(PLACE_PREFIX) for k in arrays):
            raise ValueError(
                f"a model's state may not use the names {PLACE_META!r}, {PLACE_PREFIX}*"
            )
        arrays.update(
            {PLACE_PREFIX + k: np.ascontiguousarray(v) for k, v in place.state_arrays().items()}
        )
        state = {**state, PLACE_META: place.state_meta()}
    clash = _RESERVED & set(state)
    if clash or "meta" in arrays:
        raise ValueError(f"a model's state may not use the names {sorted(clash) or ['meta']}")
    for name, a in arrays.items():
        if a.dtype not in _DTYPES:
            raise ValueError(f"state array {name!r} has dtype {a.dtype}, not one a file holds")
        if a.dtype.kind == "f" and not np.isfinite(a).all():
            raise StateFileError(
                f"{target}: not saved: the {model.name} model's {name} holds NaN or infinite"
                " values, which would not load again; the file is left as it was"
            )
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "model": model.name,
        "arrays": {k: {"dtype": a.dtype.str, "shape": list(a.shape)} for k, a in arrays.items()},
        "habsom_version": __version__,
        **state,
    }
    try:
        text = json.dumps(meta, sort_keys=True, allow_nan=False)
    except ValueError:
        raise StateFileError(
            f"{target}: not saved: the {model.name} model's metadata holds NaN or infinite"
            " values; the file is left as it was"
        ) from None
    meta_bytes = np.frombuffer(text.encode(), dtype=np.uint8)
    members: dict[str, Any] = {"meta": meta_bytes, **arrays}
    with atomic_path(target) as tmp, tmp.open("wb") as fh:
        np.savez(fh, **members)


def load_state(path: str | os.PathLike[str], *, model: str | None = None) -> NoveltyModel:
    """Read a model from a state file; raise :class:`StateFileError` for any defect.

    Parameters
    ----------
    path : path-like
    model : str, optional
        Refuse a file that holds another model than this registry name.
    """
    p = Path(path)
    name, state, arrays = read_state(p)  # the place section left out
    if model is not None and name != model:
        raise StateFileError(f"{p}: holds a {name!r} model, not a {model!r} model")
    try:
        cls = model_class(name)
    except ModelNotAvailableError as exc:
        raise StateFileError(f"{p}: {exc}") from None
    try:
        return cls.from_state(state, arrays)
    except (TypeError, ValueError) as exc:
        raise StateFileError(f"{p}: {exc}") from None


def read_state(
    path: str | os.PathLike[str],
) -> tuple[str, dict[str, Any], dict[str, np.ndarray[Any, Any]]]:
    """A state file's model name, its state metadata and its arrays, checked as
    :func:`load_state` checks them, before any model is rebuilt (for a model that wraps
    another and rebuilds itself); :class:`StateFileError` for any defect. A place section
    (:func:`read_place`) is left out."""
    name, state, arrays = _read_file(Path(path))
    state.pop(PLACE_META, None)
    return name, state, {k: v for k, v in arrays.items() if not k.startswith(PLACE_PREFIX)}


def read_place(
    path: str | os.PathLike[str],
) -> tuple[dict[str, Any], dict[str, np.ndarray[Any, Any]]] | None:
    """A state file's place section, checked as :func:`read_state` checks the file: its
    metadata and its arrays (names without ``place__``); ``None`` when it has none."""
    _, state, arrays = _read_file(Path(path))
    if PLACE_META not in state:
        return None
    n = len(PLACE_PREFIX)
    return state[PLACE_META], {k[n:]: v for k, v in arrays.items() if k.startswith(PLACE_PREFIX)}


def load_place(path: str | os.PathLike[str]) -> PlaceMemory | None:
    """The place memory saved beside a model in ``path`` (``None`` when there is none);
    :class:`~habsom.core.place.PlaceStateError` for a bad place section, nothing built."""
    from habsom.core.place import PlaceMemory, PlaceStateError

    section = read_place(path)
    if section is None:
        return None
    try:
        return PlaceMemory.from_state(*section)
    except PlaceStateError as exc:
        raise PlaceStateError(f"{path}: {exc}") from None


def _read_file(p: Path) -> tuple[str, dict[str, Any], dict[str, np.ndarray[Any, Any]]]:
    """The model name, the whole state metadata and every array of a file, checked."""

    def fail(problem: str) -> StateFileError:
        return StateFileError(f"{p}: {problem}")

    if not p.is_file():
        raise fail("no such file")
    if p.stat().st_size == 0:
        raise fail("the file is empty")
    if not zipfile.is_zipfile(p):
        raise fail(f"not a {FORMAT} file (not an .npz archive; truncated or corrupt?)")
    try:
        with zipfile.ZipFile(p) as zf:
            return _read(zf, fail)
    except StateFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, KeyError, ValueError, RuntimeError) as exc:
        raise fail(f"corrupt archive ({type(exc).__name__}: {exc})") from None


def _read(
    zf: zipfile.ZipFile, fail: Fail
) -> tuple[str, dict[str, Any], dict[str, np.ndarray[Any, Any]]]:
    """The model name, its state metadata and its arrays, from an open archive."""
    infolist = zf.infolist()
    if len(infolist) > _MAX_MEMBERS:
        raise fail(f"{len(infolist)} members; a state file has a handful")
    infos = {i.filename: i for i in infolist}
    for info in infolist:
        if info.compress_type != zipfile.ZIP_STORED:
            raise fail(
                f"member {info.filename} is compressed; state files store their members"
                " uncompressed (a compressed member could inflate without bound)"
            )
        if info.compress_size != info.file_size:
            raise fail(f"member {info.filename} declares two different sizes")
    if "meta.npy" not in infos:
        raise fail(f"expected members including meta.npy, found {sorted(infos)}")
    if infos["meta.npy"].file_size > _META_LIMIT + _NPY_HEADER:
        raise fail("metadata member is implausibly large")
    meta = _read_meta(zf, fail)
    if meta["version"] == 1:
        meta = _from_version_1(meta)
    declared = _declared_arrays(meta, fail)
    members = {"meta.npy"} | {f"{k}.npy" for k in declared}
    if set(infos) != members:
        raise fail(f"expected members {sorted(members)}, found {sorted(infos)}")
    arrays = {}
    for key, (dtype, shape) in declared.items():
        info = infos[f"{key}.npy"]
        if info.file_size > math.prod(shape) * dtype.itemsize + _NPY_HEADER:
            raise fail(f"member {key}.npy is larger than its declared shape allows")
        with zf.open(info) as fh:
            arrays[key] = _read_npy(fh, key, info.file_size, dtype, shape, fail)
    name = meta["model"]
    state = {k: v for k, v in meta.items() if k not in _RESERVED}
    return name, state, arrays


def _read_meta(zf: zipfile.ZipFile, fail: Fail) -> dict[str, Any]:
    size = zf.getinfo("meta.npy").file_size
    with zf.open("meta.npy") as fh:
        version = np.lib.format.read_magic(fh)
        shape, _, dtype = _read_header(fh, version)
        if dtype != np.uint8 or len(shape) != 1:
            raise fail("metadata member is not a byte array")
        raw = _read_data(fh, "metadata", size, dtype, shape, False, fail)
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise fail(f"metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise fail(
            f"not a {FORMAT} file (format={meta.get('format') if isinstance(meta, dict) else None!r})"
        )
    if meta.get("version") not in _READS:
        raise fail(
            f"unsupported {FORMAT} version {meta.get('version')!r} (this habsom reads"
            f" {', '.join(map(str, _READS))})"
        )
    return meta


def _from_version_1(meta: dict[str, Any]) -> dict[str, Any]:
    """A version-1 file's metadata in version 2's layout: a SOM with weights and efficacy.

    Version 1 knew one readout (the efficacy); its filters get the readout defaults, with an
    automatic scale that has recorded nothing yet.
    """
    out = {k: v for k, v in meta.items() if k not in _RESERVED}
    out.update(format=FORMAT, version=1, model="som")
    rows, cols, dim = (meta.get(k) for k in ("rows", "cols", "dim"))
    arrays: dict[str, Any] = {
        "weights": {"dtype": "<f8", "shape": [rows, cols, dim]},
        "efficacy": {"dtype": "<f8", "shape": [rows, cols]},
    }
    out["arrays"] = arrays
    return out


def _declared_arrays(
    meta: dict[str, Any], fail: Fail
) -> dict[str, tuple[np.dtype[Any], tuple[int, ...]]]:
    model = meta.get("model")
    if not isinstance(model, str):
        raise fail(f"metadata names no model (model={model!r})")
    decl = meta.get("arrays")
    if not isinstance(decl, dict) or not decl:
        raise fail("metadata declares no arrays")
    out: dict[str, tuple[np.dtype[Any], tuple[int, ...]]] = {}
    for key, spec in decl.items():
        if not (isinstance(key, str) and key.isidentifier() and key != "meta"):
            raise fail(f"metadata declares an array with an invalid name {key!r}")
        shape = spec.get("shape") if isinstance(spec, dict) else None
        if not isinstance(shape, list) or not all(
            isinstance(n, int) and not isinstance(n, bool) and 0 <= n <= 1 << 40 for n in shape
        ):
            raise fail(f"metadata {key!r}: shape {shape!r} must be a list of sizes")
        try:
            dtype = np.dtype(spec["dtype"])
        except (TypeError, ValueError, KeyError):
            raise fail(f"metadata {key!r}: dtype {spec.get('dtype')!r} is not a dtype") from None
        if dtype not in _DTYPES:
            raise fail(f"metadata {key!r}: dtype {dtype} is not one a state file holds")
        out[key] = (dtype, tuple(shape))
    return out


def _read_header(fh: IO[bytes], version: tuple[int, int]) -> tuple[tuple[int, ...], bool, Any]:
    import tokenize

    try:
        if version == (1, 0):
            return np.lib.format.read_array_header_1_0(fh)
        if version == (2, 0):
            return np.lib.format.read_array_header_2_0(fh)
    except (tokenize.TokenError, SyntaxError) as exc:  # numpy parses the header as Python
        raise ValueError(f"malformed .npy header ({exc})") from None
    raise ValueError(f"unsupported .npy version {version}")


def _read_npy(
    fh: IO[bytes],
    key: str,
    size: int,
    dtype: np.dtype[Any],
    shape: tuple[int, ...],
    fail: Fail,
) -> np.ndarray[Any, Any]:
    """One ``.npy`` member: its header checked against the declaration before any allocation."""
    version = np.lib.format.read_magic(fh)
    got_shape, fortran, got_dtype = _read_header(fh, version)
    if got_dtype != dtype:
        raise fail(f"{key} has dtype {got_dtype}, expected {dtype}")
    if tuple(got_shape) != shape:
        raise fail(f"{key} has shape {tuple(got_shape)}, metadata says {shape}")
    return _read_data(fh, key, size, dtype, shape, fortran, fail)


def _read_data(
    fh: IO[bytes],
    key: str,
    size: int,
    dtype: np.dtype[Any],
    shape: tuple[int, ...],
    fortran: bool,
    fail: Fail,
) -> np.ndarray[Any, Any]:
    """The array's bytes, read only when the member really holds exactly that many."""
    if dtype.hasobject:
        raise fail(f"{key} holds Python objects (pickle), which a state file never does")
    nbytes = math.prod(shape) * dtype.itemsize
    held = size - fh.tell()
    if held != nbytes:
        raise fail(
            f"{key} declares shape {shape} ({nbytes} bytes) but its member holds {held} bytes"
        )
    data = fh.read(nbytes)
    if len(data) != nbytes:
        raise fail(f"{key} is truncated")
    flat = np.frombuffer(data, dtype=dtype)
    return np.array(flat.reshape(shape, order="F" if fortran else "C"), order="C")
