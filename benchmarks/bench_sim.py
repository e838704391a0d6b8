"""Speed of the simulator's sonar ring against the same scene cast with shapely.

Run: ``.venv/bin/python benchmarks/bench_sim.py`` (needs the ``bench`` extra for shapely);
``--echo`` prints instead the table comparing the echo model with "every edge echoes".

Scene: corridor A* (the office, the door leaf, the low box) with four cabinets in the office,
about 50 wall segments. Poses: along the corridor's 10 m route. Each scan is 16 sonars x 5
rays. Rounds are interleaved and the median is reported, on one pinned core where the OS
allows; compare only the ratios, the machine is shared.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from collections.abc import Callable
from importlib import resources

import numpy as np
from numpy.typing import NDArray

from habsom.sim import SonarModel, parse_environment
from habsom.sim import _raycast as K
from habsom.sim.geometry import compile_geometry

CABINETS = "".join(
    f"""
[[walls]]
surface = "breezeblock"
height_m = 1.8
closed = true
points = [[{x:.2f}, -2.9], [{x + 0.5:.2f}, -2.9], [{x + 0.5:.2f}, -2.4], [{x:.2f}, -2.4]]
"""
    for x in (6.2, 7.0, 8.0, 8.8)
)


def scene() -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    text = resources.files("habsom.sim.environments").joinpath("A_star.toml").read_text()
    env = parse_environment(text + CABINETS, source="bench")
    g = compile_geometry(env, SonarModel())
    return g.seg, g.pts


def poses(n: int) -> NDArray[np.float64]:
    rng = np.random.default_rng(0)
    p = np.empty((n, 3))
    p[:, 0] = np.linspace(0.5, 10.5, n)
    p[:, 1] = 0.6 + rng.uniform(-0.05, 0.05, n)
    p[:, 2] = rng.uniform(-0.1, 0.1, n)
    return p


def main() -> None:
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    import shapely
    from shapely.geometry import MultiLineString

    model = SonarModel()
    seg, pts = scene()
    no_pts = np.zeros((0, 8))
    ray_dirs = (model.angles[:, None] + model.ray_offsets[None, :]).ravel()  # 80 rays
    mount = model.mount_radius_m
    P = poses(4000)
    out_r = np.empty(16)
    out_f = np.empty(16, dtype=np.int64)
    out_80 = np.empty(len(ray_dirs))

    def per_scan(points: np.ndarray) -> Callable[[], int]:
        """One compiled call per scan from Python, against ``points`` as point reflectors."""

        def run() -> int:
            for x, y, h in P:
                K.sonar_ring(
                    x,
                    y,
                    h,
                    seg,
                    points,
                    model.angles,
                    model.ray_offsets,
                    mount,
                    model.half_cone,
                    model.height_m,
                    out_r,
                    out_f,
                )
            return len(P)

        return run

    full = per_scan(pts)
    rays_only = per_scan(no_pts)

    batch_r = np.empty((len(P), 16))
    batch_f = np.empty((len(P), 16), dtype=np.int64)

    def batched() -> int:
        K.sonar_scans(P, seg, pts, model.beam, batch_r, batch_f)
        return len(P)

    tall = seg[seg[:, 8] >= model.height_m]
    mls = MultiLineString([[(s[0], s[1]), (s[2], s[3])] for s in tall])
    shapely.prepare(mls)
    Ps = P[::20]  # shapely is slow: 200 poses a round

    def shapely_rays() -> int:
        for x, y, h in Ps:
            a = h + ray_dirs
            sx = x + mount * np.cos(h + np.repeat(model.angles, model.rays))
            sy = y + mount * np.sin(h + np.repeat(model.angles, model.rays))
            ex, ey = sx + 7.0 * np.cos(a), sy + 7.0 * np.sin(a)
            lines = shapely.linestrings(np.stack([np.stack([sx, sy], 1), np.stack([ex, ey], 1)], 1))
            hits = shapely.intersection(lines, mls)
            shapely.distance(shapely.points(sx, sy), hits)
        return len(Ps)

    # agreement: first-hit distances of the 80 rays, numba vs shapely, at 50 poses
    worst = 0.0
    for x, y, h in P[::80]:
        src = np.repeat(model.angles, model.rays)
        for k, (a, s0) in enumerate(zip(ray_dirs, src, strict=True)):
            sx, sy = x + mount * math.cos(h + s0), y + mount * math.sin(h + s0)
            t, _ = K._first_hit(sx, sy, math.cos(h + a), math.sin(h + a), seg, model.height_m)
            line = shapely.linestrings(
                [[sx, sy], [sx + 7 * math.cos(h + a), sy + 7 * math.sin(h + a)]]
            )
            d = float(shapely.distance(shapely.points(sx, sy), shapely.intersection(line, mls)))
            if math.isfinite(t) and t < 7.0:
                worst = max(worst, abs(t - d))
            out_80[k] = t
    full(), batched(), rays_only(), shapely_rays()  # warm up (compile)
    engines: dict[str, Callable[[], int]] = {
        "habsom.sim, numba: full sonar model, one call per scan from Python": full,
        "habsom.sim, numba: full sonar model, a batch of poses per call": batched,
        "habsom.sim, numba: rays only (no point reflectors), one call per scan": rays_only,
        "shapely 2 (vectorised): 80 rays against one prepared MultiLineString": shapely_rays,
    }
    rates: dict[str, list[float]] = {k: [] for k in engines}
    order = list(engines)
    rng = np.random.default_rng(1)
    for _ in range(7):
        rng.shuffle(order)
        for name in order:
            t0 = time.perf_counter()
            n = engines[name]()
            rates[name].append(n / (time.perf_counter() - t0))
    med = {k: statistics.median(v) for k, v in rates.items()}
    base = med["shapely 2 (vectorised): 80 rays against one prepared MultiLineString"]
    print(
        f"scene: {len(seg)} segments ({len(tall)} at sonar height), {len(pts)} point reflectors;"
        f" 16 sonars x {model.rays} rays; median of 7 interleaved rounds, one core"
    )
    print(f"numba and shapely first-hit distances agree to {worst:.1e} m")
    print()
    print("| engine | sonar scans/s | vs shapely |")
    print("|---|---:|---:|")
    for name in engines:
        print(f"| {name} | {med[name]:,.0f} | {med[name] / base:.0f}x |")


def echo_table(seeds: int = 10) -> None:
    """The echo model's effect: corridor A and B with reflector strengths, and without."""
    from habsom import NoveltyFilter
    from habsom.sim import load_environment, run_trial

    a, b = load_environment("A"), load_environment("B")
    print(f"mean over {seeds} seeds; filter trained by 5 learning trials in A (forgetting on)")
    print()
    print(
        "| echo model | A: scans with labels | A: sd of sonars 0,1,15 (m) | A after training:"
        " novelty, plain-wall scans | A: door scans | B: door scans |"
    )
    print("|---|---:|---:|---:|---:|---:|")
    for model in ("aperture", "every_edge"):
        sm = SonarModel(echo_model=model)
        lab, sd, plain, door_a, door_b = [], [], [], [], []
        for s in range(seeds):
            f = NoveltyFilter(16, seed=s)
            for k in range(5):
                run_trial(a, seed=100 * s + k, filt=f, sonar=sm)
            ta = run_trial(a, seed=100 * s + 50, filt=f, learn=False, sonar=sm)
            tb = run_trial(b, seed=100 * s + 60, filt=f, learn=False, sonar=sm)
            assert ta.novelty is not None and tb.novelty is not None
            lab.append(np.mean([bool(x) for x in ta.labels]))
            sd.append(float(ta.ranges[:, [0, 1, 15]].std(axis=0).mean()))
            is_plain = np.array([not x for x in ta.labels])
            plain.append(float(ta.novelty[is_plain].mean()) if is_plain.any() else math.nan)
            da = np.array([any(n.startswith("door") for n in x) for x in ta.labels])
            db = np.array([any(n.startswith("door") for n in x) for x in tb.labels])
            door_a.append(float(ta.novelty[da].mean()))
            door_b.append(float(tb.novelty[db].mean()))
        finite = [v for v in plain if math.isfinite(v)]
        quiet = f"{np.mean(finite):.3f}" if finite else "no plain-wall scans"
        print(
            f"| {model} | {100 * np.mean(lab):.0f}% | {np.mean(sd):.2f} | {quiet} | "
            f"{np.mean(door_a):.3f} | {np.mean(door_b):.3f} |"
        )


if __name__ == "__main__":
    echo_table() if "--echo" in sys.argv else main()
