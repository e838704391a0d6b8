"""Pictures of an environment: walls, features, the route and the sonar cones at one scan."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from habsom.sim.environment import Environment
from habsom.sim.geometry import compile_geometry
from habsom.sim.robot import RobotParams
from habsom.sim.sensors import SonarModel
from habsom.sim.trial import Trial
from habsom.viz.colours import CONE, ROUTE, SURFACE_COLOURS, feature_colour
from habsom.viz.errors import FigureError

__all__ = ["default_scan", "plot_environment"]


def default_scan(env: Environment, trial: Trial) -> int:
    """The labelled scan nearest the first open door (else the first door), else the middle."""
    for wanted in ("open_door", "door"):
        for f in env.feature_list:
            if f.kind != wanted:
                continue
            hits = [i for i, lab in enumerate(trial.labels) if f.name in lab]
            if hits:
                cx = (f.extent[0] + f.extent[2]) / 2
                cy = (f.extent[1] + f.extent[3]) / 2
                d = np.hypot(trial.x_m[hits] - cx, trial.y_m[hits] - cy)
                return hits[int(np.argmin(d))]
    return len(trial) // 2


def plot_environment(
    env: Environment,
    path: str | os.PathLike[str],
    *,
    trial: Trial | None = None,
    scan: int | None = None,
    sonar: SonarModel | None = None,
    robot: RobotParams | None = None,
) -> int | None:
    """Draw ``env`` to ``path`` (PNG); with a trial, its route and the cones at ``scan``.

    Returns the index of the scan whose cones were drawn (``None`` without a trial).
    Walls lower than the sonar ring are dashed; each feature's extent is a shaded box. The
    robot is drawn at ``robot.radius_m`` (default: :class:`~habsom.sim.robot.RobotParams`).
    """
    from habsom.viz.figures import pyplot, save_figure

    plt = pyplot()
    sonar = sonar or SonarModel()
    radius = (robot or RobotParams()).radius_m
    x0, y0, x1, y1 = env.bounds()
    w, h = x1 - x0, y1 - y0
    driven = trial is not None and len(trial) > 0
    if trial is not None and driven:
        w = min(w, float(np.ptp(trial.path[:, 0])) + 3.0)
    fig_w = 14.0
    fig, ax = plt.subplots(figsize=(fig_w, max(3.0, min(9.0, 0.8 * fig_w * h / w + 1.4))))
    _draw_features(ax, env)
    _draw_walls(ax, env, sonar)
    chosen: int | None = None
    if trial is not None and driven:
        chosen = _draw_trial(ax, env, trial, scan, sonar, radius)
        x0 = max(x0, float(trial.path[:, 0].min()) - 1.5)  # the part the route runs through
        x1 = min(x1, float(trial.path[:, 0].max()) + 1.5)
    else:
        from matplotlib.patches import Circle

        st = env.start
        ax.add_patch(Circle((st.x_m, st.y_m), radius, fill=False, color=ROUTE))
        ax.set_title(f"{env.name}: {env.description}", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.6)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7, frameon=False)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    return chosen


def _draw_features(ax: Any, env: Environment) -> None:
    """Each feature's extent, shaded in its kind's colour, with its name and kind above."""
    from matplotlib.patches import Rectangle

    for f in env.feature_list:
        fx0, fy0, fx1, fy1 = f.extent
        c = feature_colour(f.kind)
        ax.add_patch(Rectangle((fx0, fy0), fx1 - fx0, fy1 - fy0, color=c, alpha=0.18, lw=0))
        ax.annotate(
            f"{f.name}\n({f.kind})",
            ((fx0 + fx1) / 2, fy1),
            ha="center",
            va="bottom",
            fontsize=7,
            color=c,
            xytext=(0, 2),
            textcoords="offset points",
        )


def _draw_walls(ax: Any, env: Environment, sonar: SonarModel) -> None:
    """Walls by surface (dashed below the sonar ring), feature surfaces, corners and edges."""
    colours = {s: SURFACE_COLOURS[i % len(SURFACE_COLOURS)] for i, s in enumerate(env.surfaces)}
    geo = compile_geometry(env, sonar)
    seen_surface: set[str] = set()
    for wall in env.walls:
        p = np.asarray(wall.points + ((wall.points[0],) if wall.closed else ()))
        low = wall.height_m < sonar.height_m
        label = None
        if wall.surface not in seen_surface:
            seen_surface.add(wall.surface)
            label = wall.surface
        ax.plot(
            p[:, 0],
            p[:, 1],
            color=colours[wall.surface],
            lw=1.6,
            ls="--" if low else "-",
            label=label,
        )
    # Segments inside features take the feature's surface: redraw those.
    for k in range(geo.seg.shape[0]):
        fid = int(geo.seg[k, 9])
        if fid >= 0 and env.feature_list[fid].surface:
            s = env.feature_list[fid].surface
            assert s is not None
            ax.plot(
                geo.seg[k, [0, 2]],
                geo.seg[k, [1, 3]],
                color=colours[s],
                lw=2.2,
                ls="--" if geo.seg[k, 8] < sonar.height_m else "-",
            )
            if s not in seen_surface:
                seen_surface.add(s)
                ax.plot([], [], color=colours[s], lw=2.2, label=s)
    concave = geo.pts[:, 7] > 0.5
    tall = geo.pts[:, 3] >= sonar.height_m
    ax.plot(
        geo.pts[concave & tall, 0],
        geo.pts[concave & tall, 1],
        "v",
        ms=3,
        color="#2c3e50",
        label="concave corner (retro-reflector)",
    )
    ax.plot(
        geo.pts[~concave & tall, 0],
        geo.pts[~concave & tall, 1],
        "o",
        ms=2.5,
        mfc="none",
        color="#2c3e50",
        label="convex edge (weak)",
    )


def _draw_trial(
    ax: Any,
    env: Environment,
    trial: Trial,
    scan: int | None,
    sonar: SonarModel,
    radius: float,
) -> int:
    """The route, the labelled scans and the cones at ``scan``; returns the scan drawn."""
    from matplotlib.patches import Circle, Wedge

    ax.plot(trial.path[:, 0], trial.path[:, 1], color=ROUTE, lw=1.0, label="route")
    ax.plot(trial.x_m, trial.y_m, ".", color=ROUTE, ms=2.5)
    labelled = np.array([bool(lab) for lab in trial.labels])
    ax.plot(
        trial.x_m[labelled],
        trial.y_m[labelled],
        ".",
        color="#e74c3c",
        ms=4,
        label="scan with feature labels",
    )
    chosen = default_scan(env, trial) if scan is None else scan
    if not 0 <= chosen < len(trial):
        raise FigureError(f"scan={chosen} must lie in 0..{len(trial) - 1}")
    _cones(ax, trial, chosen, sonar, radius, Wedge, Circle)
    ax.add_patch(Wedge((0, 0), 0, 0, 1, color=CONE, alpha=0.5, label="sonar cone to its reading"))
    ax.add_patch(Wedge((0, 0), 0, 0, 1, fill=False, color="0.6", label="sonar without echo"))
    lab = ";".join(trial.labels[chosen]) or "plain wall"
    ax.set_title(
        f"{env.name}: {env.description}\nsonar cones at scan {chosen} "
        f"({trial.distance_m[chosen]:.1f} m travelled; sees: {lab})",
        fontsize=9,
    )
    return chosen


def _cones(
    ax: Any, trial: Trial, i: int, sonar: SonarModel, radius: float, wedge: Any, circle: Any
) -> None:
    x, y, h = float(trial.x_m[i]), float(trial.y_m[i]), float(trial.heading_rad[i])
    ax.add_patch(circle((x, y), radius, fill=False, color="black", lw=0.8))
    ax.arrow(x, y, 0.3 * math.cos(h), 0.3 * math.sin(h), width=0.01, color="black")
    half = math.degrees(sonar.half_cone)
    for s, a in enumerate(sonar.angles):
        r = float(trial.ranges[i, s])
        theta = math.degrees(h + a)
        cx = x + sonar.mount_radius_m * math.cos(h + a)
        cy = y + sonar.mount_radius_m * math.sin(h + a)
        echo = r < trial.max_range_m
        if echo:  # the cone out to the (smoothed) reading
            ax.add_patch(
                wedge((cx, cy), r, theta - half, theta + half, color=CONE, alpha=0.5, lw=0)
            )
        else:  # no echo within the threshold: a short grey outline shows the direction
            ax.add_patch(
                wedge((cx, cy), 0.5, theta - half, theta + half, fill=False, color="0.6", lw=0.5)
            )
        if s == 0:
            ax.annotate("sonar_0", (cx, cy), fontsize=6, xytext=(4, 2), textcoords="offset points")
