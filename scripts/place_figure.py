"""The picture of docs/place.md: novelty along the corridor where a door closed, with and
without place.

Run: ``python scripts/place_figure.py [--seed 0] [--out docs/place.png]``. The benchmark's
``door-closes`` scenario (:func:`habsom.evaluation.scenarios.build_scenario`): the robot
learns corridor A* (door_2 open) in three passes, then drives corridor A (door_2 closed)
twice. The place-aware default (:data:`~habsom.core.place_novelty.PLACE_PRESET`, a GWR read by
the range readout, with a place memory keyed by the metres since the first scan of each pass)
learns the learning passes, then scores the first test pass frozen. The upper panel is the
model's scan readout (the novelty without place), the lower one the place-aware readout
(``noisy-or``); the shaded spans are the scans the observable labels call novel (the closed
door, where a sonar reads more than 5 cm from the open door's twin pass). The AUROC in each
panel's title is over both test passes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from habsom.core.place_novelty import PLACE_PRESET, PlaceNovelty
from habsom.evaluation.metrics import auroc
from habsom.evaluation.scenarios import Scenario, build_scenario
from habsom.models.registry import make_model
from habsom.viz.colours import ROUTE, feature_colour
from habsom.viz.figures import pyplot, save_figure

Array = NDArray[np.float64]


def along(position: Array, starts: tuple[int, ...]) -> Array:
    """Metres along the route: each scan's position less that of its pass's first scan."""
    first = np.zeros(len(position), dtype=np.int64)
    first[list(starts)] = list(starts)
    return np.asarray(position - position[np.maximum.accumulate(first)], dtype=np.float64)


def readouts(sc: Scenario, seed: int) -> tuple[Array, Array]:
    """The test phase's novelty without place (the scan readout) and with it (noisy-or)."""
    assert sc.learn_position is not None
    kw = {k: v for k, v in PLACE_PRESET.items() if k != "model"}
    model = make_model(PLACE_PRESET["model"], sc.learn.shape[1], seed=seed, **kw)
    pn = PlaceNovelty(model, kind="distance")
    pn.fit(sc.learn, along(sc.learn_position, sc.learn_segments))
    res = pn.trace(sc.test, along(sc.position, sc.segments), learn=False)
    return res.scan, res.novelty


def _spans(x: Array, flags: NDArray[np.bool_]) -> list[tuple[float, float]]:
    """The stretches of ``x`` where ``flags`` hold (half a spacing either side)."""
    half = float(np.median(np.diff(x))) / 2 if len(x) > 1 else 0.05
    edges = np.flatnonzero(np.diff(np.concatenate([[0], flags.astype(np.int8), [0]])))
    return [
        (float(x[a]) - half, float(x[b - 1]) + half)
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def draw(path: Path, seed: int) -> None:
    """Build the scenario, score it both ways, draw the figure."""
    sc = build_scenario("door-closes", seed)
    scan, placed = readouts(sc, seed)
    first = slice(0, sc.segments[1] if len(sc.segments) > 1 else len(sc.test))
    x = along(sc.position, sc.segments)[first]
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.2), sharex=True, sharey=True)
    rows = (
        ("without place: the scan readout (range)", scan, ROUTE),
        (
            "with place: noisy-or of the scan and place readouts",
            placed,
            feature_colour("open_door"),
        ),
    )
    for ax, (title, novelty, colour) in zip(axes, rows, strict=True):
        for a, b in _spans(x, sc.labels[first]):
            ax.axvspan(a, b, color=feature_colour("door"), alpha=0.25, lw=0)
        ax.plot(x, novelty[first], color=colour, lw=1.4)
        ax.set_title(f"{title}: AUROC {auroc(sc.labels, novelty):.3f}", fontsize=10, loc="left")
        ax.set_ylabel("novelty")
        ax.set_ylim(-0.02, 1.05)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("metres along the corridor (first test pass)")
    axes[0].plot([], [], color=feature_colour("door"), alpha=0.4, lw=8, label="labelled novel")
    axes[0].legend(loc="upper right", fontsize=9, frameon=False)
    fig.suptitle(
        f"A door that closes: learned open (corridor A*, 3 passes), seen closed (A); seed {seed}",
        fontsize=11,
    )
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("docs/place.png"))
    args = parser.parse_args(argv)
    draw(args.out, args.seed)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
