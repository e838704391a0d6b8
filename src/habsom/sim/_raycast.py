"""Compiled ray casting: the sonar ring, the infra-red ring and the robot's clearance.

The one module of the simulator that does geometry per scan; everything else prepares the
arrays it reads. Walls are straight segments, one row each of ``seg``:

====  ==========================================================================
col   meaning
====  ==========================================================================
0-3   ``x0, y0, x1, y1``: end points (m)
4-5   ``nx, ny``: unit normal pointing into free space
6     ``cos(theta_c)``: cosine of the surface's critical angle of incidence
7     ``r_det``: range (m) within which the face's specular echo is detected
8     height of the top of the segment above the floor (m)
9     feature index (-1: plain wall)
====  ==========================================================================

Point reflectors (the vertices of the wall outlines: concave corners and convex edges) are
one row each of ``pts``: ``x, y, r_det, height, feature, seg_a, seg_b, concave`` where
``seg_a``, ``seg_b`` are the indices of the two segments meeting there (-1 for none).

A sonar reading is the nearest echo among (a) the rays of the beam, each ending at the first
segment it meets and echoing only if it meets it within the critical angle and within
``r_det``, and (b) the point reflectors inside the beam cone, within their ``r_det``, facing
the sensor and in line of sight. No multi-path: a ray that glances off a surface is lost.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Rays starting closer than this to a surface do not see it (guards self-intersection).
T_EPS = 1e-12


@njit(cache=True, nogil=True, inline="always")
def _crossing(
    sx: float, sy: float, dx: float, dy: float, seg: np.ndarray, k: int
) -> tuple[float, float, float]:
    """Where the line ``s + t d`` crosses segment ``k`` (``a + u (b - a)``): ``(den, nt, nu)``
    with ``t = nt / den`` and ``u = nu / den``; ``den == 0``: parallel."""
    ex = seg[k, 2] - seg[k, 0]
    ey = seg[k, 3] - seg[k, 1]
    ax = seg[k, 0] - sx
    ay = seg[k, 1] - sy
    return dx * ey - dy * ex, ax * ey - ay * ex, ax * dy - ay * dx


@njit(cache=True, nogil=True, inline="always")
def _offset_to(x: float, y: float, seg: np.ndarray, k: int) -> tuple[float, float]:
    """The vector from ``(x, y)`` to the nearest point of segment ``k``."""
    ex = seg[k, 2] - seg[k, 0]
    ey = seg[k, 3] - seg[k, 1]
    L2 = ex * ex + ey * ey
    u = 0.0
    if L2 > 0.0:
        u = min(1.0, max(0.0, ((x - seg[k, 0]) * ex + (y - seg[k, 1]) * ey) / L2))
    return seg[k, 0] + u * ex - x, seg[k, 1] + u * ey - y


@njit(cache=True, nogil=True, inline="always")
def _ray_meets(sx: float, sy: float, dx: float, dy: float, seg: np.ndarray, k: int) -> float:
    """``t`` where the ray ``s + t d`` (``t > T_EPS``) meets segment ``k``, ``inf`` if it
    does not (tested on ``t`` and ``u`` after the division)."""
    den, nt, nu = _crossing(sx, sy, dx, dy, seg, k)
    if den == 0.0:
        return np.inf  # parallel: a ray along a face never returns from it
    t = nt / den
    u = nu / den
    return np.inf if t <= T_EPS or u < 0.0 or u > 1.0 else t


@njit(cache=True, nogil=True, inline="always")
def _ray_meets_signed(sx: float, sy: float, dx: float, dy: float, seg: np.ndarray, k: int) -> float:
    """:func:`_ray_meets` with the sign tests on the numerators (no division until the
    segment is met): the same ``t``, a number :func:`_ray_meets` computes too."""
    den, nt, nu = _crossing(sx, sy, dx, dy, seg, k)
    if den == 0.0:
        return np.inf
    sign = -1.0 if den < 0.0 else 1.0
    if sign * nt <= 0.0 or sign * nu < 0.0 or sign * nu > sign * den:
        return np.inf
    t = nt / den
    return np.inf if t <= T_EPS else t


@njit(cache=True, nogil=True, inline="always")
def _first_hit(
    sx: float, sy: float, dx: float, dy: float, seg: np.ndarray, min_height: float
) -> tuple[float, int]:
    """Nearest segment of height ``>= min_height`` met by the ray ``s + t d`` (``t > 0``).

    Returns ``(t, k)``, ``(inf, -1)`` when the ray meets nothing. ``t`` is a true distance
    when ``d`` is a unit vector.
    """
    best = np.inf
    best_k = -1
    for k in range(seg.shape[0]):
        if seg[k, 8] >= min_height:
            t = _ray_meets(sx, sy, dx, dy, seg, k)
            if t < best:
                best, best_k = t, k
    return best, best_k


@njit(cache=True, nogil=True, inline="always")
def _first_hit_among(
    sx: float, sy: float, dx: float, dy: float, seg: np.ndarray, cand: np.ndarray, n_cand: int
) -> tuple[float, int]:
    """:func:`_first_hit` over the segments ``cand[:n_cand]`` only (already height-filtered),
    by :func:`_ray_meets_signed`."""
    best = np.inf
    best_k = -1
    for c in range(n_cand):
        t = _ray_meets_signed(sx, sy, dx, dy, seg, cand[c])
        if t < best:
            best, best_k = t, cand[c]
    return best, best_k


@njit(cache=True, nogil=True, inline="always")
def _blocked(sx: float, sy: float, pts: np.ndarray, p: int, seg: np.ndarray, height: float) -> bool:
    """Whether a segment of height ``>= height``, other than the two meeting at reflector
    ``p``, cuts the open line from ``s`` to that reflector."""
    dx = pts[p, 0] - sx
    dy = pts[p, 1] - sy
    skip_a = int(pts[p, 5])
    skip_b = int(pts[p, 6])
    for k in range(seg.shape[0]):
        if k in (skip_a, skip_b) or seg[k, 8] < height:
            continue
        den, nt, nu = _crossing(sx, sy, dx, dy, seg, k)
        if den == 0.0:
            continue
        t = nt / den
        if t <= 1e-9 or t >= 1.0 - 1e-9:
            continue
        u = nu / den
        if 0.0 <= u <= 1.0:
            return True
    return False


@njit(cache=True, nogil=True, inline="always")
def _faces(sx: float, sy: float, seg: np.ndarray, k: int) -> bool:
    """Whether the point ``s`` lies strictly on the free side of segment ``k``."""
    if k < 0:
        return True
    side: float = (sx - seg[k, 0]) * seg[k, 4] + (sy - seg[k, 1]) * seg[k, 5]
    return side > 0.0


@njit(cache=True, nogil=True)
def sonar_ring(
    x: float,
    y: float,
    heading: float,
    seg: np.ndarray,
    pts: np.ndarray,
    angles: np.ndarray,
    offsets: np.ndarray,
    mount_radius: float,
    half_cone: float,
    height: float,
    out_range: np.ndarray,
    out_feature: np.ndarray,
) -> None:
    """First echo of each sonar of a ring at pose ``(x, y, heading)``.

    Parameters
    ----------
    x, y, heading : float
        Robot centre (m) and heading (rad, counter-clockwise from +x).
    seg, pts : ndarray
        Segments and point reflectors (see the module docstring).
    angles : ndarray, shape (n_sonars,)
        Sonar axes relative to the heading (rad).
    offsets : ndarray, shape (n_rays,)
        Ray directions relative to a sonar's axis (rad), spanning the beam cone.
    mount_radius : float
        Distance of each transducer from the robot centre (m).
    half_cone : float
        Half the beam width (rad): point reflectors inside it can echo.
    height : float
        Height of the ring (m); lower segments and reflectors are not seen.
    out_range : ndarray, shape (n_sonars,)
        Filled with the distance (m) from the transducer to the first echo, ``inf`` if none.
    out_feature : ndarray of int64, shape (n_sonars,)
        Filled with the feature index of the echoing reflector (-1: plain wall or none).

    Notes
    -----
    Two exact culls keep the work small. Per scan: a segment farther from the robot than every
    detection range (plus the mount radius) can neither echo nor hide a nearer echo. Per
    sonar: a segment with both ends outside the same edge of the beam's wedge meets no ray.
    """
    n_seg = seg.shape[0]
    cos_half = math.cos(half_cone)
    near = np.empty(n_seg, dtype=np.int64)
    pnear = np.empty(pts.shape[0], dtype=np.int64)
    n_near, n_pnear = _within_reach(x, y, seg, pts, mount_radius, height, near, pnear)
    co = np.cos(offsets)
    so = np.sin(offsets)
    lo = offsets.min()  # the beam's outermost rays, relative to its axis
    hi = offsets.max()
    cand = np.empty(n_seg, dtype=np.int64)
    edges = (math.cos(lo), math.sin(lo), math.cos(hi), math.sin(hi))
    for s in range(angles.shape[0]):
        a = heading + angles[s]
        ca = math.cos(a)
        sa = math.sin(a)
        axis = (x + mount_radius * ca, y + mount_radius * sa, ca, sa)  # transducer, direction
        n_cand = _in_wedge(axis, edges, seg, near, n_near, cand)
        best, best_f = _wall_echo(axis, co, so, seg, cand, n_cand)
        best, best_f = _point_echo(axis, cos_half, height, seg, pts, pnear, n_pnear, best, best_f)
        out_range[s] = best
        out_feature[s] = best_f


@njit(cache=True, nogil=True, inline="always")
def _within_reach(
    x: float,
    y: float,
    seg: np.ndarray,
    pts: np.ndarray,
    mount_radius: float,
    height: float,
    near: np.ndarray,
    pnear: np.ndarray,
) -> tuple[int, int]:
    """The per-scan cull: into ``near`` the segments of sonar height within reach of the
    centre, into ``pnear`` the point reflectors within their own detection range of it (plus
    the mount radius); returns how many of each."""
    reach = 0.0
    for k in range(seg.shape[0]):
        reach = max(reach, seg[k, 7])
    for p in range(pts.shape[0]):
        reach = max(reach, pts[p, 2])
    reach += mount_radius
    n_near = 0
    for k in range(seg.shape[0]):
        if seg[k, 8] < height:
            continue
        qx, qy = _offset_to(x, y, seg, k)
        if qx * qx + qy * qy <= reach * reach:
            near[n_near] = k
            n_near += 1
    n_pnear = 0
    for p in range(pts.shape[0]):
        if pts[p, 3] < height:
            continue
        vx = pts[p, 0] - x
        vy = pts[p, 1] - y
        lim = pts[p, 2] + mount_radius
        if vx * vx + vy * vy <= lim * lim:
            pnear[n_pnear] = p
            n_pnear += 1
    return n_near, n_pnear


@njit(cache=True, nogil=True, inline="always")
def _in_wedge(
    axis: tuple[float, float, float, float],
    edges: tuple[float, float, float, float],
    seg: np.ndarray,
    near: np.ndarray,
    n_near: int,
    cand: np.ndarray,
) -> int:
    """The per-sonar cull: into ``cand`` the near segments that are not wholly outside one
    edge of the beam's wedge (``edges``: cos and sin of its lowest and highest ray).

    ``axis``, here and in :func:`_wall_echo` and :func:`_point_echo`, is the sonar's
    transducer and direction ``(sx, sy, cos a, sin a)``."""
    sx, sy, ca, sa = axis
    clo, slo, chi, shi = edges
    lx = ca * clo - sa * slo  # direction a + lo
    ly = sa * clo + ca * slo
    rx = ca * chi - sa * shi  # direction a + hi
    ry = sa * chi + ca * shi
    n_cand = 0
    for c in range(n_near):
        k = near[c]
        ax = seg[k, 0] - sx
        ay = seg[k, 1] - sy
        bx = seg[k, 2] - sx
        by = seg[k, 3] - sy
        if lx * ay - ly * ax < 0.0 and lx * by - ly * bx < 0.0:
            continue  # both ends clockwise of the lowest ray
        if rx * ay - ry * ax > 0.0 and rx * by - ry * bx > 0.0:
            continue  # both ends counter-clockwise of the highest ray
        cand[n_cand] = k
        n_cand += 1
    return n_cand


@njit(cache=True, nogil=True, inline="always")
def _wall_echo(
    axis: tuple[float, float, float, float],
    co: np.ndarray,
    so: np.ndarray,
    seg: np.ndarray,
    cand: np.ndarray,
    n_cand: int,
) -> tuple[float, int]:
    """The nearest wall echo of one sonar over its rays: distance (``inf``: none) and the
    feature index of the wall (-1: plain wall or none)."""
    sx, sy, ca, sa = axis
    best = np.inf
    best_f = -1
    if n_cand > 0:
        for o in range(co.shape[0]):
            dx = ca * co[o] - sa * so[o]  # direction a + offsets[o]
            dy = sa * co[o] + ca * so[o]
            t, k = _first_hit_among(sx, sy, dx, dy, seg, cand, n_cand)
            if k < 0 or t >= best or t > seg[k, 7]:
                continue
            if abs(dx * seg[k, 4] + dy * seg[k, 5]) >= seg[k, 6]:
                best = t
                best_f = int(seg[k, 9])
    return best, best_f


@njit(cache=True, nogil=True, inline="always")
def _point_echo(
    axis: tuple[float, float, float, float],
    cos_half: float,
    height: float,
    seg: np.ndarray,
    pts: np.ndarray,
    pnear: np.ndarray,
    n_pnear: int,
    best: float,
    best_f: int,
) -> tuple[float, int]:
    """A point reflector (corner or edge) nearer than the wall echo ``best``, if any, in the
    beam cone and in sight: its distance and feature index, else ``(best, best_f)``."""
    sx, sy, ca, sa = axis
    for c in range(n_pnear):
        p = pnear[c]
        vx = pts[p, 0] - sx
        vy = pts[p, 1] - sy
        d2 = vx * vx + vy * vy
        if d2 >= best * best or d2 > pts[p, 2] * pts[p, 2]:
            continue
        dist = math.sqrt(d2)
        if dist <= T_EPS or vx * ca + vy * sa < dist * cos_half:
            continue  # outside the beam cone
        ka = int(pts[p, 5])
        kb = int(pts[p, 6])
        fa = _faces(sx, sy, seg, ka)
        fb = _faces(sx, sy, seg, kb)
        if pts[p, 7] > 0.5:
            if not (fa and fb):
                continue  # a concave corner echoes only into its opening
        elif not (fa or fb):
            continue  # a convex edge is hidden behind its own faces
        if _blocked(sx, sy, pts, p, seg, height):
            continue
        best = dist
        best_f = int(pts[p, 4])
    return best, best_f


@njit(cache=True, nogil=True)
def sonar_scans(
    poses: np.ndarray,
    seg: np.ndarray,
    pts: np.ndarray,
    beam: tuple[np.ndarray, np.ndarray, float, float, float],
    out_range: np.ndarray,
    out_feature: np.ndarray,
) -> None:
    """:func:`sonar_ring` at each row ``(x, y, heading)`` of ``poses``; outputs ``(n, n_sonars)``.

    ``beam`` is the ring as :func:`sonar_ring` takes it, ``(angles, offsets, mount_radius,
    half_cone, height)`` (:attr:`habsom.sim.sensors.SonarModel.beam`).
    """
    angles, offsets, mount_radius, half_cone, height = beam
    for i in range(poses.shape[0]):
        x, y, heading = poses[i, 0], poses[i, 1], poses[i, 2]
        sonar_ring(
            x,
            y,
            heading,
            seg,
            pts,
            angles,
            offsets,
            mount_radius,
            half_cone,
            height,
            out_range[i],
            out_feature[i],
        )


@njit(cache=True, nogil=True)
def ray_ring(
    x: float,
    y: float,
    heading: float,
    seg: np.ndarray,
    angles: np.ndarray,
    mount_radius: float,
    height: float,
    max_range: float,
    out_range: np.ndarray,
) -> None:
    """One ray per sensor, any angle of incidence (the infra-red ring).

    Fills ``out_range`` with the distance (m) from each sensor to the first segment of height
    ``>= height`` along its axis, ``inf`` beyond ``max_range``.
    """
    for s in range(angles.shape[0]):
        a = heading + angles[s]
        ca = math.cos(a)
        sa = math.sin(a)
        t, _ = _first_hit(x + mount_radius * ca, y + mount_radius * sa, ca, sa, seg, height)
        out_range[s] = t if t <= max_range else np.inf


@njit(cache=True, nogil=True)
def clearance(x: float, y: float, seg: np.ndarray) -> float:
    """Distance (m) from the point ``(x, y)`` to the nearest segment of any height."""
    best = np.inf
    for k in range(seg.shape[0]):
        qx, qy = _offset_to(x, y, seg, k)
        d = math.sqrt(qx * qx + qy * qy)
        if d < best:
            best = d
    return best
