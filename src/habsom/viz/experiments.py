"""Figures in the paper's manner: novelty against distance, one panel per trial in order,
a strip of the environment's features along the route above each panel, and the spread
over seeds shown (median line, interquartile band, 10-90% band).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.experiments.claims import QUIET
from habsom.experiments.protocol import NoveltyTrace
from habsom.viz.colours import FEATURE_COLOURS, feature_colour

__all__ = ["KIND_COLOURS", "on_grid", "plot_evidence", "plot_experiment", "plot_recovery"]

KIND_COLOURS = FEATURE_COLOURS  # the one table, under the name this module has exported

#: A column of panels: (column heading, [(panel title, the trial over seeds), ...]).
Column = tuple[str, Sequence[tuple[str, Sequence[NoveltyTrace]]]]


def on_grid(trials: Sequence[NoveltyTrace], spacing_m: float = 0.1) -> NDArray[np.float64]:
    """Novelty of each seed's trial on a common distance grid, shape ``(seeds, bins)`` (NaN gaps)."""
    idx = [np.rint(t.distance_m / spacing_m).astype(int) for t in trials]
    n = max(int(i.max()) + 1 for i in idx if i.size) if trials else 0
    out = np.full((len(trials), n), np.nan)
    for k, (t, i) in enumerate(zip(trials, idx, strict=True)):
        out[k, i] = t.novelty
    return out


def _feature_spans(
    trials: Sequence[NoveltyTrace], spacing_m: float
) -> list[tuple[str, str, float, float]]:
    """``(name, kind, start m, end m)`` of where at least half of the seeds' scans see a feature."""
    kinds = trials[0].kinds
    n = max(int(np.rint(t.distance_m.max() / spacing_m)) + 1 for t in trials)
    spans = []
    for name, kind in kinds.items():
        seen = np.zeros(n)
        for t in trials:
            i = np.rint(t.distance_m / spacing_m).astype(int)
            seen[i] += np.array([name in lab for lab in t.labels], dtype=float)
        mask = seen >= 0.5 * len(trials)
        # contiguous runs
        edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(int), [0]))))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            spans.append((name, kind, a * spacing_m - spacing_m / 2, b * spacing_m - spacing_m / 2))
    return spans


def _panel(
    ax_strip: Any,
    ax: Any,
    title: str,
    trials: Sequence[NoveltyTrace],
    spacing_m: float,
    xmax: float,
) -> None:
    grid = on_grid(trials, spacing_m)
    x = spacing_m * np.arange(grid.shape[1])
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            p10, p25, p50, p75, p90 = np.nanpercentile(grid, [10, 25, 50, 75, 90], axis=0)
    ax.fill_between(x, p10, p90, color="#9ecae1", alpha=0.45, lw=0, label="10-90% of seeds")
    ax.fill_between(x, p25, p75, color="#3182bd", alpha=0.45, lw=0, label="25-75%")
    ax.plot(x, p50, color="#08306b", lw=1.1, label="median")
    ax.axhline(QUIET, color="#c0392b", lw=0.7, ls="--", label=f"quiet < {QUIET:g}")
    ax.set_ylim(-0.02, 1.25)  # headroom for the panel's title above novelty 1
    ax.set_xlim(0, xmax)
    ax.set_yticks([0, 0.5, 1])
    ax.grid(alpha=0.25)
    ax.set_ylabel("novelty", fontsize=8)
    ax.tick_params(labelsize=7)
    t0 = trials[0]
    mode = "learning" if t0.learn else "non-learning"
    if t0.learn:
        mode += ", forgetting on" if t0.forget else ", forgetting off"
    ax.text(
        0.005,
        0.985,
        f"{title}: {t0.env}, {mode}",
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=8,
        fontweight="bold",
        bbox={"facecolor": "white", "alpha": 0.8, "lw": 0, "pad": 1},
    )
    # The feature strip: where (most seeds') scans see each feature, one lane per feature.
    ax_strip.set_xlim(0, xmax)
    spans = _feature_spans(trials, spacing_m)
    lanes = sorted(
        {name for name, *_ in spans}, key=lambda n: min(a for m, _, a, _ in spans if m == n)
    )
    ax_strip.set_ylim(len(lanes) or 1, 0)
    for name, kind, a, b in spans:
        k = lanes.index(name)
        ax_strip.barh(k + 0.5, b - a, left=a, height=0.8, color=feature_colour(kind))
    for k, name in enumerate(lanes):
        a = min(a for m, _, a, _ in spans if m == name)
        ax_strip.text(a - 0.05, k + 0.5, name, ha="right", va="center", fontsize=6)
    if not lanes:
        ax_strip.text(0.05, 0.5, "no features (plain wall or open space)", fontsize=6, va="center")
    ax_strip.set_xticks([])
    ax_strip.set_yticks([])
    for s in ax_strip.spines.values():
        s.set_visible(False)


def plot_experiment(
    path: str | os.PathLike[str],
    columns: Sequence[Column],
    *,
    title: str,
    spacing_m: float = 0.1,
) -> None:
    """Draw an experiment: columns of panels, each a feature strip over novelty vs distance."""
    from habsom.viz.figures import pyplot, save_figure

    plt = pyplot()
    nrows = max(len(panels) for _, panels in columns)
    ncols = len(columns)
    fig = plt.figure(figsize=(6.2 * ncols, 1.9 * nrows + 1.3))
    gs = fig.add_gridspec(
        2 * nrows,
        ncols,
        height_ratios=[0.4, 1.0] * nrows,
        hspace=0.25,
        wspace=0.18,
        left=0.1 / ncols * 2,
        right=0.99,
        top=1 - 0.75 / (1.9 * nrows + 1.3),
        bottom=0.85 / (1.9 * nrows + 1.3),
    )
    xmax = max(float(t.distance_m.max()) for _, panels in columns for _, ts in panels for t in ts)
    first_ax = None
    for j, (heading, panels) in enumerate(columns):
        for i, (ptitle, trials) in enumerate(panels):
            ax_s = fig.add_subplot(gs[2 * i, j])
            ax = fig.add_subplot(gs[2 * i + 1, j])
            _panel(ax_s, ax, ptitle, trials, spacing_m, xmax)
            if i == 0:
                ax_s.annotate(
                    heading,
                    (0, 1),
                    xytext=(0, 14),
                    textcoords="offset points",
                    xycoords="axes fraction",
                    fontsize=10,
                    fontweight="bold",
                )
            if i == len(panels) - 1:
                ax.set_xlabel("distance travelled (m)", fontsize=8)
            else:
                ax.set_xticklabels([])
            first_ax = first_ax or ax
    if first_ax is not None:
        handles, labels = first_ax.get_legend_handles_labels()
        kinds = sorted(
            {
                t.kinds[name]
                for _, ps in columns
                for _, ts in ps
                for t in ts
                for lab in t.labels
                for name in lab
                if name in t.kinds
            }
        )
        from matplotlib.patches import Patch

        handles += [Patch(color=feature_colour(k)) for k in kinds]
        labels += [k.replace("_", " ") for k in kinds]
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=11)
    save_figure(fig, path, dpi=100)


def plot_evidence(
    path: str | os.PathLike[str],
    per_config: dict[str, list[dict[str, float]]],
) -> None:
    """Three panels over seeds: the neighbour/all-pairs weight distance ratio and the habituated
    units after Experiment 1, and the open door's first-scan novelty in A* trials L1 and L3."""
    from habsom.viz.figures import pyplot, save_figure

    plt = pyplot()
    names = list(per_config)
    fig, (a1, a0, a2) = plt.subplots(1, 3, figsize=(15, 3.8))
    data = [[q["neighbour_ratio"] for q in per_config[n]] for n in names]
    a1.boxplot(data, tick_labels=names)
    a1.axhline(1.0, color="k", lw=0.6, ls=":")
    a1.set_ylabel("neighbour / all-pairs weight distance\n(lower: neighbours more alike)")
    a1.set_title("after Experiment 1: are neighbours copies? (1 = unordered map)", fontsize=9)
    a1.tick_params(axis="x", labelsize=8, rotation=20)
    a0.boxplot([[q["habituated_units"] for q in per_config[n]] for n in names], tick_labels=names)
    a0.set_ylabel("units with y < 0.5, of the map")
    a0.set_title("after Experiment 1 (forgetting off): how full is the map?", fontsize=9)
    a0.tick_params(axis="x", labelsize=8, rotation=20)
    w = 0.35
    xs = np.arange(len(names))
    for off, key, lab in (
        (-w / 2, "open_door_first_L1", "L1"),
        (w / 2, "open_door_first_L3", "L3"),
    ):
        vals = [np.array([q[key] for q in per_config[n]]) for n in names]
        med = [np.nanmedian(v) for v in vals]
        lo = [np.nanpercentile(v, 25) for v in vals]
        hi = [np.nanpercentile(v, 75) for v in vals]
        a2.bar(
            xs + off,
            med,
            w,
            label=f"A* {lab}",
            yerr=[np.subtract(med, lo), np.subtract(hi, med)],
            capsize=3,
        )
    a2.set_xticks(xs, names, fontsize=8, rotation=20)
    a2.axhline(QUIET, color="#c0392b", lw=0.7, ls="--")
    a2.set_ylim(0, 1.05)
    a2.set_ylabel("novelty at first open-door scan")
    a2.set_title(
        "Exp. 2a (whole state): novelty at the open door's first scan of a pass\n(higher in L3 than in L1: forgotten between passes)",
        fontsize=9,
    )
    a2.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)


def plot_recovery(
    path: str | os.PathLike[str], *, tau: float = 100.0, alpha: float = 1.05, y0: float = 1.0
) -> int:
    """The ``fig1-recovery`` claim: recovery from full habituation with ``S = 0``.

    Returns the presentations needed to reach 95% of ``y0`` (marked on the figure).
    """
    from habsom.core.habituation import curve
    from habsom.experiments.claims import recovery_from_curve
    from habsom.viz.figures import pyplot, save_figure

    plt = pyplot()
    n95 = recovery_from_curve(tau, alpha, y0)
    t_max = int(1.4 * n95)
    y = curve(np.zeros(t_max), tau=tau, alpha=alpha, y0=y0, y_start=y0 - 1.0 / alpha)
    fig, ax = plt.subplots(figsize=(6.4, 3.0))
    ax.plot(np.arange(t_max + 1), y, color="#08306b", label=f"τ = {tau:g}, S = 0")
    ax.axhline(0.95 * y0, color="#c0392b", lw=0.7, ls="--", label="95% of y₀")
    ax.axvline(n95, color="#7f7f7f", lw=0.7, ls=":")
    ax.annotate(
        f"{n95} presentations",
        (n95, 0.95 * y0),
        xytext=(-110, -40),
        textcoords="offset points",
        arrowprops={"arrowstyle": "->", "lw": 0.7},
        fontsize=9,
    )
    ax.set_xlabel("presentations since the stimulus stopped")
    ax.set_ylabel("synaptic efficacy y(t)")
    ax.set_ylim(0, 1.05 * y0)
    ax.set_title(
        "Recovery from complete habituation (paper: 'about 280 presentations')", fontsize=10
    )
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    return n95
