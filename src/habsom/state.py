"""State files: a filter saved to one ``.npz`` file, versioned, without pickle, written atomically.

Format ``habsom-state`` version 1 is a NumPy ``.npz`` (zip) archive of exactly three arrays:

``weights``
    float64, shape ``(rows, cols, dim)``: the map's weights.
``efficacy``
    float64, shape ``(rows, cols)``: the synaptic efficacies.
``meta``
    uint8: UTF-8 JSON ``{"format": "habsom-state", "version": 1, "rows", "cols", "dim",
    "n_learned", "params": {eta, eta_neighbour, radius, alpha, y0, tau_winner,
    tau_neighbour, tau_recover, stimulus}, "habsom_version"}``.

Reading never unpickles (``allow_pickle=False``), checks every member's declared size
before it is inflated, and validates shapes, dtypes, finiteness and parameters; any problem
raises :class:`~habsom.errors.StateFileError` naming the file. Writing goes to a temporary
file in the target's folder, is flushed to disk, then renamed over the target, so a crash
leaves either the old file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from habsom._atomic import atomic_path
from habsom.errors import StateFileError

if TYPE_CHECKING:
    from habsom.filter import NoveltyFilter

__all__ = ["FORMAT", "VERSION", "load_state", "save_state"]

FORMAT = "habsom-state"
VERSION = 1
_MEMBERS = {"weights.npy", "efficacy.npy", "meta.npy"}
_META_LIMIT = 1 << 20  # bytes of JSON
_NPY_HEADER = 4096  # generous allowance for a .npy header


def save_state(path: str | os.PathLike[str], filt: NoveltyFilter) -> None:
    """Write ``filt`` to ``path`` atomically (format documented in this module)."""
    from habsom import __version__

    target = Path(path)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "rows": filt.rows,
        "cols": filt.cols,
        "dim": filt.dim,
        "n_learned": filt.n_learned,
        "params": filt.params.to_dict(),
        "habsom_version": __version__,
    }
    meta_bytes = np.frombuffer(json.dumps(meta, sort_keys=True).encode(), dtype=np.uint8)
    with atomic_path(target) as tmp, tmp.open("wb") as fh:
        np.savez(fh, weights=filt.weights, efficacy=filt.efficacy, meta=meta_bytes)


def load_state(path: str | os.PathLike[str]) -> NoveltyFilter:
    """Read a filter from a state file; raise :class:`StateFileError` for any defect."""
    p = Path(path)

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
            infos = {i.filename: i for i in zf.infolist()}
            if set(infos) != _MEMBERS:
                raise fail(f"expected members {sorted(_MEMBERS)}, found {sorted(infos)}")
            if infos["meta.npy"].file_size > _META_LIMIT + _NPY_HEADER:
                raise fail("metadata member is implausibly large")
            meta = _read_meta(zf, fail)
            rows, cols, dim = (_positive_int(meta, k, fail) for k in ("rows", "cols", "dim"))
            limits = {"weights.npy": rows * cols * dim * 8, "efficacy.npy": rows * cols * 8}
            for name, nbytes in limits.items():
                if infos[name].file_size > nbytes + _NPY_HEADER:
                    raise fail(f"member {name} is larger than its declared shape allows")
            w = _read_array(zf, "weights.npy", (rows, cols, dim), fail)
            y = _read_array(zf, "efficacy.npy", (rows, cols), fail)
    except StateFileError:
        raise
    except (zipfile.BadZipFile, OSError, EOFError, KeyError, ValueError, RuntimeError) as exc:
        raise fail(f"corrupt archive ({type(exc).__name__}: {exc})") from None

    from habsom.filter import FilterParams, NoveltyFilter

    params = meta.get("params")
    if not isinstance(params, dict):
        raise fail("metadata has no 'params' object")
    try:
        fp = FilterParams(**params)
    except (TypeError, ValueError) as exc:
        raise fail(f"invalid parameters: {exc}") from None
    n = meta.get("n_learned", 0)
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise fail(f"n_learned={n!r} must be a non-negative integer")
    return NoveltyFilter._from_state(w, y, fp, n)


def _read_meta(zf: zipfile.ZipFile, fail: Any) -> dict[str, Any]:
    with zf.open("meta.npy") as fh:
        raw = np.lib.format.read_array(fh, allow_pickle=False)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise fail("metadata member is not a byte array")
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise fail(f"metadata is not valid JSON ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise fail(
            f"not a {FORMAT} file (format={meta.get('format') if isinstance(meta, dict) else None!r})"
        )
    if meta.get("version") != VERSION:
        raise fail(
            f"unsupported {FORMAT} version {meta.get('version')!r} (this habsom reads {VERSION})"
        )
    return meta


def _positive_int(meta: dict[str, Any], key: str, fail: Any) -> int:
    v = meta.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 1 << 24:
        raise fail(f"metadata {key}={v!r} must be a positive integer")
    return v


def _read_array(zf: zipfile.ZipFile, name: str, shape: tuple[int, ...], fail: Any) -> np.ndarray:
    with zf.open(name) as fh:
        a = np.lib.format.read_array(fh, allow_pickle=False)
    if a.dtype != np.float64:
        raise fail(f"{name[:-4]} has dtype {a.dtype}, expected float64")
    if a.shape != shape:
        raise fail(f"{name[:-4]} has shape {a.shape}, metadata says {shape}")
    if not np.isfinite(a).all():
        raise fail(f"{name[:-4]} holds NaN or infinite values")
    return np.ascontiguousarray(a)
