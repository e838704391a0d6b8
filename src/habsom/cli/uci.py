"""``habsom uci``: the real-data result on the UCI wall-following robot (24 real sonars).

Four clockwise laps of one room at 9 Hz, 5,456 scans. The laps are not marked in the data,
so they are taken as four equal quarters of the log. Four conditions, each over many seeds:

1. learning, forgetting off: novelty should fall from lap 1 to lap 2 and stay low;
2. a non-learning pass over the whole log after the four laps;
3. learning with forgetting on at the paper's ``tau_recover = 100`` presentations, which at
   9 Hz is 11 s, so a lap (about 150 s) is many forgetting time constants long;
4. learning with forgetting on, the time constant stated per second (300 s, see
   :mod:`habsom.timebase`), i.e. 2,700 presentations.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from numpy.typing import NDArray

from habsom.cli._common import console, user_errors
from habsom.cli.app import app

UCI_DEFAULT = Path("data/uci-wall-following/sensor_readings_24.data")
COMMAND = "habsom uci --out results/uci --seeds 20"


def lap_means(novelty: NDArray[np.float64], laps: int = 4) -> NDArray[np.float64]:
    """Mean novelty of each of ``laps`` equal quarters, for each row (seed) of ``novelty``."""
    parts = np.array_split(np.arange(novelty.shape[-1]), laps)
    return np.stack([novelty[..., p].mean(axis=-1) for p in parts], axis=-1)


def run_conditions(
    X: NDArray[np.float64], seeds: int, *, rate: float, tau_recover_s: float
) -> dict[str, NDArray[np.float64]]:
    """Novelty of every scan, shape ``(seeds, n)``, under each of the four conditions."""
    from habsom import NoveltyFilter
    from habsom.timebase import to_presentations

    tau_s = to_presentations(tau_recover_s, "second", rate=rate)
    out = {k: np.empty((seeds, len(X))) for k in ("learn", "test", "forget", "forget_s")}
    for s in range(seeds):
        f = NoveltyFilter(X.shape[1], seed=s)
        out["learn"][s] = f.process(X, forget=False)
        out["test"][s] = f.process(X, learn=False)
        out["forget"][s] = NoveltyFilter(X.shape[1], seed=s).process(X, forget=True)
        g = NoveltyFilter(X.shape[1], seed=s, tau_recover=tau_s)
        out["forget_s"][s] = g.process(X, forget=True)
    return out


def _figure(
    path: Path, runs: dict[str, NDArray[np.float64]], labels: dict[str, str], rate: float
) -> None:
    from habsom._atomic import atomic_path
    from habsom.figures import pyplot

    plt = pyplot()
    n = next(iter(runs.values())).shape[1]
    t = np.arange(n) / rate
    bounds = [p[0] / rate for p in np.array_split(np.arange(n), 4)[1:]]
    fig, axes = plt.subplots(len(runs), 1, figsize=(8.5, 7.2), sharex=True)
    for ax, (key, nov) in zip(axes, runs.items(), strict=True):
        ax.plot(t, nov[0], lw=0.5, color="0.7", label="seed 0")
        ax.plot(t, nov.mean(0), lw=0.8, color="C0", label=f"mean of {nov.shape[0]} seeds")
        means = lap_means(nov).mean(0)
        edges = [0.0, *bounds, n / rate]
        for k, m in enumerate(means):
            ax.hlines(
                m, edges[k], edges[k + 1], color="C3", lw=1.6, label="lap mean" if k == 0 else None
            )
        for b in bounds:
            ax.axvline(b, color="k", lw=0.6, ls="--")
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("novelty")
        ax.set_title(labels[key], fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=7, ncols=3)
    axes[-1].set_xlabel(
        "time (s) at 9 Hz; dashed: lap boundaries (four equal quarters, laps are not marked)"
    )
    fig.suptitle("habsom on the UCI wall-following robot: 24 real sonars, four laps", fontsize=11)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)


@app.command()
def uci(
    data: Annotated[Path, typer.Option(help="UCI sensor_readings_24.data.")] = UCI_DEFAULT,
    out: Annotated[Path, typer.Option(help="Folder for figure, table and JSON.")] = Path(
        "results/uci"
    ),
    seeds: Annotated[int, typer.Option(min=1, help="Filters (seeds) per condition.")] = 20,
    max_range: Annotated[float, typer.Option(help="Sonar threshold, metres.")] = 4.0,
    tau_recover_s: Annotated[
        float, typer.Option(help="Forgetting time constant of condition 4, seconds.")
    ] = 300.0,
) -> None:
    """Four laps of a real room: novelty per lap, learning, non-learning and forgetting."""
    from habsom._atomic import check_outputs
    from habsom.io import read_log
    from habsom.io.prepare import to_inputs
    from habsom.io.uci import RATE_HZ

    with user_errors():
        if out.exists() and not out.is_dir():
            raise NotADirectoryError(f"--out {out}: a file, not a folder")
        out.mkdir(parents=True, exist_ok=True)
        check_outputs([out / n for n in ("novelty.png", "table.md", "results.json")], inputs=[data])
        log = read_log(data, "uci")
        X = to_inputs(log, max_range=max_range)
        runs = run_conditions(X, seeds, rate=RATE_HZ, tau_recover_s=tau_recover_s)
        tau_p = tau_recover_s * RATE_HZ
        labels = {
            "learn": "1. learning, forgetting off",
            "test": "2. non-learning pass after the four laps",
            "forget": "3. learning, forgetting on, tau_recover = 100 presentations (11 s at 9 Hz)",
            "forget_s": f"4. learning, forgetting on, tau_recover = {tau_recover_s:g} s "
            f"(--time-base second --rate 9: {tau_p:g} presentations)",
        }
        per_seed = {k: lap_means(v) for k, v in runs.items()}
        ratio = per_seed["learn"][:, 0] / per_seed["learn"][:, 1]
        lap4_le_lap2 = per_seed["learn"][:, 3] <= per_seed["learn"][:, 1]
        result: dict[str, Any] = {
            "command": COMMAND,
            "data": str(data),
            "scans": len(X),
            "sensors": X.shape[1],
            "seeds": seeds,
            "laps": "not marked in the data: four equal quarters of the log",
            "max_range_m": max_range,
            "rate_hz": RATE_HZ,
            "conditions": labels,
            "lap_means": {k: v.mean(0).round(4).tolist() for k, v in per_seed.items()},
            "lap_means_sd_over_seeds": {k: v.std(0).round(4).tolist() for k, v in per_seed.items()},
            "lap1_over_lap2": {
                "min": round(float(ratio.min()), 3),
                "mean": round(float(ratio.mean()), 3),
                "seeds_at_least_1.5": int((ratio >= 1.5).sum()),
            },
            "seeds_lap4_le_lap2": int(lap4_le_lap2.sum()),
        }
        out.mkdir(parents=True, exist_ok=True)
        _figure(out / "novelty.png", runs, labels, RATE_HZ)
        rows = ["| condition | lap 1 | lap 2 | lap 3 | lap 4 |", "|---|---|---|---|---|"]
        for k, name in labels.items():
            m, sd = per_seed[k].mean(0), per_seed[k].std(0)
            cells = " | ".join(f"{a:.3f} ± {b:.3f}" for a, b in zip(m, sd, strict=True))
            rows.append(f"| {name} | {cells} |")
        summary = (
            f"lap 1 / lap 2 (forgetting off): min {ratio.min():.2f}, mean {ratio.mean():.2f}; "
            f"{int((ratio >= 1.5).sum())}/{seeds} seeds >= 1.5; lap 4 <= lap 2 in "
            f"{int(lap4_le_lap2.sum())}/{seeds} seeds"
        )
        from habsom._atomic import atomic_path

        table = (
            f"Mean novelty per lap (± s.d. over {seeds} seeds) on `{data}`: {len(X)} scans, "
            f"24 sonars, 9 Hz. Laps are not marked in the data: four equal quarters.\n\n"
            + "\n".join(rows)
            + f"\n\n{summary}\n\nCommand: `{COMMAND}`\n"
        )
        with atomic_path(out / "table.md") as tmp:
            tmp.write_text(table, encoding="utf-8")
        with atomic_path(out / "results.json") as tmp:
            tmp.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    console.print("\n".join(rows), highlight=False)
    console.print(summary, highlight=False)
    console.print(f"wrote {out / 'novelty.png'}, {out / 'table.md'}, {out / 'results.json'}")
