"""Figures (matplotlib, the ``plot`` extra): habituation curves and novelty over time."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from habsom.core.habituation import curve
from habsom.errors import MissingExtraError

__all__ = [
    "figure1_stimulus",
    "plot_habituation_curves",
    "plot_lap_novelty",
    "plot_novelty",
    "pyplot",
    "save_figure",
]


def pyplot() -> Any:
    """matplotlib's pyplot on the non-interactive Agg backend, or a clear error without it."""
    try:
        import matplotlib
    except ImportError:
        raise MissingExtraError.of("plot", "figures need matplotlib") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure1_stimulus(n: int = 140) -> np.ndarray:
    """The paper's Figure 1 stimulus: ``S = 1`` until t=60, 0 until t=100, then 1 again."""
    t = np.arange(n)
    return np.where((t < 60) | (t >= 100), 1.0, 0.0)


def plot_habituation_curves(
    path: str | os.PathLike[str],
    *,
    taus: Sequence[float] = (3.33, 14.33),
    alpha: float = 1.05,
    y0: float = 1.0,
    n: int = 140,
) -> None:
    """Draw the paper's Figure 1: efficacy under the on-off-on stimulus for several ``tau``.

    Every curve is computed (its parameters checked as a model checks them) before
    anything is drawn."""
    s = figure1_stimulus(n)
    curves = [(tau, curve(s, tau=tau, alpha=alpha, y0=y0)) for tau in taus]
    plt = pyplot()
    fig, (ax, axs) = plt.subplots(
        2, 1, figsize=(6.4, 4.2), sharex=True, gridspec_kw={"height_ratios": [4, 1]}
    )
    for tau, y in curves:
        ax.plot(np.arange(n + 1), y, label=f"τ = {tau:g}")
    ax.set_ylabel("synaptic efficacy y(t)")
    ax.set_ylim(0, 1.05 * y0)
    ax.legend(loc="upper left", bbox_to_anchor=(0.1, 0.92))
    ax.set_title(f"Stanley's habituation, α = {alpha:g}, y₀ = {y0:g} (paper's Figure 1)")
    ax.grid(alpha=0.3)
    axs.step(np.arange(n), s, where="post", color="k")
    axs.set_ylabel("S(t)")
    axs.set_xlabel("presentation t")
    axs.set_ylim(-0.2, 1.2)
    fig.tight_layout()
    save_figure(fig, path)


def plot_novelty(
    path: str | os.PathLike[str],
    panels: Sequence[tuple[str, ArrayLike]],
    *,
    x: ArrayLike | None = None,
    xlabel: str = "scan",
    title: str | None = None,
    threshold: float | None = None,
) -> None:
    """Novelty against scan index (or ``x``), one panel per (title, novelty) pair.

    With ``threshold``, each panel also draws the threshold as a dashed line and marks the
    novel scans (novelty at or above it), counted in its legend."""
    plt = pyplot()
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(8, 1.6 + 1.4 * len(panels)), sharex=True, squeeze=False
    )
    for ax, (name, nov) in zip(axes[:, 0], panels, strict=True):
        v = np.asarray(nov, dtype=float)
        xs = np.arange(v.size) if x is None else np.asarray(x, dtype=float)[: v.size]
        ax.plot(xs, v, lw=0.7, color="C0", label="novelty")
        finite = v[np.isfinite(v)]
        low, high = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        top = max(1.05, 1.02 * high)
        if threshold is not None:
            _mark_novel(ax, xs, v, threshold)
            top += 0.2 * (top - min(low, 0.0))  # room for the legend above the data
        ax.set_ylim(min(-0.02, low), top)
        keep = (min(0.0, low) - 1e-9, max(1.0, high) + 1e-9)  # no ticks in the legend's room
        ax.set_yticks([t for t in ax.get_yticks() if keep[0] <= t <= keep[1]])
        ax.set_ylabel("novelty")
        ax.set_title(name, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel(xlabel)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def _mark_novel(ax: Any, xs: np.ndarray, v: np.ndarray, threshold: float) -> None:
    """The threshold line and the novel scans (at or above it) of one panel, in its legend."""
    novel = v >= threshold
    n = int(novel.sum())
    share = f"{100 * n / v.size:.1f}%" if v.size else "0%"
    ax.axhline(threshold, color="C3", lw=0.9, ls="--", label=f"threshold {threshold:g}")
    ax.plot(xs[novel], v[novel], "o", ms=2.5, color="C3", label=f"novel: {n} of {v.size} ({share})")
    ax.legend(loc="upper center", ncol=3, fontsize=7, framealpha=0.9)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: int = 120) -> None:
    """Write ``fig`` to ``path`` atomically (its folder made if missing) and close it."""
    from habsom._atomic import atomic_path

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_path(p) as tmp:
            fig.savefig(tmp, dpi=dpi, format=p.suffix.lstrip(".").lower() or "png")
    finally:
        pyplot().close(fig)


def plot_lap_novelty(
    path: str | os.PathLike[str],
    runs: dict[str, np.ndarray],
    labels: dict[str, str],
    *,
    rate_hz: float,
    laps: int = 4,
    title: str,
) -> None:
    """Novelty over time of each condition (seed 0, mean over seeds) with each lap's mean.

    ``runs`` maps a condition to novelty of shape ``(seeds, n)``; the laps are ``laps``
    equal parts of the log.
    """
    plt = pyplot()
    n = next(iter(runs.values())).shape[1]
    t = np.arange(n) / rate_hz
    parts = np.array_split(np.arange(n), laps)
    edges = [0.0, *(p[0] / rate_hz for p in parts[1:]), n / rate_hz]
    fig, axes = plt.subplots(len(runs), 1, figsize=(8.5, 1.2 + 1.5 * len(runs)), sharex=True)
    for ax, (key, nov) in zip(np.atleast_1d(axes), runs.items(), strict=True):
        ax.plot(t, nov[0], lw=0.5, color="0.7", label="seed 0")
        ax.plot(t, nov.mean(0), lw=0.8, color="C0", label=f"mean of {nov.shape[0]} seeds")
        for k, p in enumerate(parts):
            m = float(nov[:, p].mean())
            ax.hlines(m, edges[k], edges[k + 1], color="C3", lw=1.6, label="lap mean" if k == 0 else None)  # fmt: skip
        for b in edges[1:-1]:
            ax.axvline(b, color="k", lw=0.6, ls="--")
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("novelty")
        ax.set_title(labels[key], fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(loc="upper right", fontsize=7, ncols=3)
    np.atleast_1d(axes)[-1].set_xlabel(
        f"time (s) at {rate_hz:g} Hz; dashed: lap boundaries ({laps} equal parts, "
        "laps are not marked)"
    )
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    save_figure(fig, path)
