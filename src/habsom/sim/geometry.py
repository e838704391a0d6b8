"""Turn an :class:`~habsom.sim.environment.Environment` into the arrays the kernels read.

Each wall polyline becomes segments (collinear runs merged into one face, so that a face's
size is its real length) and vertices. A vertex where the outline turns towards its free side
is a concave corner (a retro-reflector, size: its shorter face); one where it turns away, and
each end of an open polyline, is a convex edge (a weak reflector, size ``edge_size_m``).
Layouts of the arrays: see :mod:`habsom.sim._raycast`.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.sim.environment import Environment, Wall
from habsom.sim.sensors import SonarModel

__all__ = ["Geometry", "compile_geometry"]

# Turns smaller than this (rad) are treated as straight: the vertex is merged away.
_COLLINEAR = 1e-9


@dataclass(frozen=True)
class Geometry:
    """Segments and point reflectors of an environment for one sonar model.

    Attributes
    ----------
    seg : ndarray, shape (n_segments, 10)
    pts : ndarray, shape (n_points, 8)
    feature_names : tuple of str
        Feature index -> name (indices in ``seg[:, 9]`` and ``pts[:, 4]``; -1: none).
    """

    seg: NDArray[np.float64]
    pts: NDArray[np.float64]
    feature_names: tuple[str, ...]


def _merged(wall: Wall) -> list[tuple[float, float]]:
    """The wall's vertices with straight-through (collinear) ones removed."""
    p = list(wall.points)
    changed = True
    while changed and len(p) > (3 if wall.closed else 2):
        changed = False
        n = len(p)
        idx = range(n) if wall.closed else range(1, n - 1)
        for i in idx:
            a, b, c = p[i - 1], p[i], p[(i + 1) % n]
            e1 = (b[0] - a[0], b[1] - a[1])
            e2 = (c[0] - b[0], c[1] - b[1])
            cross = e1[0] * e2[1] - e1[1] * e2[0]
            dot = e1[0] * e2[0] + e1[1] * e2[1]
            if abs(math.atan2(cross, dot)) < _COLLINEAR:
                del p[i]
                changed = True
                break
    return p


#: Compiled geometry by (id of a live environment, sonar settings); an environment's entries
#: go when it is collected, so the frozen :class:`Environment` itself holds no cache.
_COMPILED: dict[tuple[int, tuple[object, ...]], Geometry] = {}


def _forget(env_id: int) -> None:
    for k in [k for k in _COMPILED if k[0] == env_id]:
        del _COMPILED[k]


def compile_geometry(env: Environment, sonar: SonarModel) -> Geometry:
    """Segments and reflectors of ``env`` with detection ranges from ``sonar``'s echo model.

    The result is kept while ``env`` lives, one per sonar setting, so a trial's scans do
    not compile the same environment again.
    """
    key = (id(env), (sonar.echo_model, sonar.max_range_m, sonar.weak_range_m, sonar.edge_size_m))
    cached = _COMPILED.get(key)
    if cached is not None:
        return cached
    names = tuple(f.name for f in env.feature_list)

    def feature_of(wall: Wall, x: float, y: float) -> tuple[int, str | None]:
        for i, f in enumerate(env.feature_list):
            if f.name == wall.feature or (wall.feature is None and f.contains(x, y)):
                return i, f.surface
        return -1, None

    segs: list[list[float]] = []
    pts: list[list[float]] = []
    for wall in env.walls:
        p = _merged(wall)
        n = len(p)
        edges = [(i, (i + 1) % n) for i in range(n if wall.closed else n - 1)]
        first = len(segs)
        lengths = []
        for i, j in edges:
            (x0, y0), (x1, y1) = p[i], p[j]
            L = math.hypot(x1 - x0, y1 - y0)
            lengths.append(L)
            ex, ey = (x1 - x0) / L, (y1 - y0) / L
            nx, ny = (-ey, ex) if wall.free_side == "left" else (ey, -ex)
            fid, fsurf = feature_of(wall, (x0 + x1) / 2, (y0 + y1) / 2)
            crit = env.surfaces[fsurf or wall.surface].critical_angle_deg
            segs.append(
                [
                    x0,
                    y0,
                    x1,
                    y1,
                    nx,
                    ny,
                    math.cos(math.radians(crit)),
                    sonar.detection_range(L),
                    wall.height_m,
                    float(fid),
                ]
            )
        m = len(edges)
        for v in range(n):
            # incoming segment (ends at v) and outgoing segment (starts at v), local indices
            k_in = v - 1 if v > 0 else (m - 1 if wall.closed else -1)
            k_out = v if v < m else -1
            fid, _ = feature_of(wall, *p[v])
            if k_in >= 0 and k_out >= 0:
                a = segs[first + k_in]
                b = segs[first + k_out]
                cross = (a[2] - a[0]) * (b[3] - b[1]) - (a[3] - a[1]) * (b[2] - b[0])
                concave = cross > 0 if wall.free_side == "left" else cross < 0
                size = min(lengths[k_in], lengths[k_out]) if concave else sonar.edge_size_m
                ka, kb = float(first + k_in), float(first + k_out)
            else:  # an open end: a convex edge
                concave = False
                size = sonar.edge_size_m
                ka = float(first + (k_in if k_in >= 0 else k_out))
                kb = -1.0
            pts.append(
                [
                    p[v][0],
                    p[v][1],
                    sonar.detection_range(size),
                    wall.height_m,
                    float(fid),
                    ka,
                    kb,
                    1.0 if concave else 0.0,
                ]
            )
    geo = Geometry(
        np.ascontiguousarray(segs, dtype=np.float64).reshape(-1, 10),
        np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 8),
        names,
    )
    if not any(k[0] == key[0] for k in _COMPILED):
        weakref.finalize(env, _forget, key[0])
    _COMPILED[key] = geo
    return geo
