"""The robot's body and its two behaviours: wall-following on the infra-red ring, or a route.

Kinematics: a synchro-drive base moves as a unicycle, forward speed ``v`` and turn rate
``omega``; one step of ``dt`` follows the exact arc. The turret keeps a fixed angle to the base
(as in the paper), so the sensors turn with the heading.

Wall-following (after the pre-trained infra-red behaviour of the paper; here a hand-written
controller on the same sensors). The infra-red hits on the followed side, taken from back to
front, give a wall direction ``alpha`` (the median slope between neighbouring hits, in the
robot's frame) and a distance ``d`` (the nearest hit's distance to that line), so a door
recess or a crack seen by one or two sensors barely moves either. Then::

    omega = s k_d (d_set - d) + k_a alpha        (s = +1 following on the right, -1 on the left)

clipped to ``+-max_turn``. With ``k_d = 0.8 /m/s`` and ``k_a = 0.8 /s`` at ``v = 0.2 m/s`` the
lateral error is critically damped with a natural frequency ``sqrt(v k_d) = 0.4 /s``. With no
hit on that side the robot curves towards it (it has passed the end of a wall); an obstacle
ahead turns it away.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from habsom.sim._checks import positive

__all__ = ["RobotParams", "follow_route", "follow_wall", "move"]


@dataclass(frozen=True)
class RobotParams:
    """The Nomad 200's body and the controllers' constants.

    Parameters
    ----------
    radius_m : float, default=0.26
        Radius of the round body.
    speed_m_s : float, default=0.2
        Forward speed.
    dt_s : float, default=0.1
        Control and sensing period: one sonar reading per step (2 cm of travel).
    max_turn_rad_s : float, default=1.5
        Largest turn rate.
    gain_distance : float, default=0.8
        ``k_d`` (rad/s per m of distance error).
    gain_angle : float, default=0.8
        ``k_a`` (1/s).
    front_margin_m : float, default=0.25
        An obstacle nearer than ``distance + front_margin`` ahead (from the body) turns the
        robot away from the followed side.
    lookahead_m : float, default=0.6
        Route mode: the pure-pursuit look-ahead distance.
    """

    radius_m: float = 0.26
    speed_m_s: float = 0.2
    dt_s: float = 0.1
    max_turn_rad_s: float = 1.5
    gain_distance: float = 0.8
    gain_angle: float = 0.8
    front_margin_m: float = 0.25
    lookahead_m: float = 0.6

    def __post_init__(self) -> None:
        for f in fields(self):
            positive(f.name, getattr(self, f.name))


def move(x: float, y: float, h: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """One exact unicycle step: the arc of speed ``v`` and turn rate ``w`` for ``dt``."""
    if abs(w) < 1e-12:
        return x + v * dt * math.cos(h), y + v * dt * math.sin(h), h
    h2 = h + w * dt
    r = v / w
    return x + r * (math.sin(h2) - math.sin(h)), y - r * (math.cos(h2) - math.cos(h)), h2


def _clip(w: float, limit: float) -> float:
    return max(-limit, min(limit, w))


def follow_wall(
    ir: NDArray[np.float64],
    angles: NDArray[np.float64],
    mount_radius: float,
    side: str,
    distance: float,
    p: RobotParams,
) -> float:
    """Turn rate from the infra-red readings ``ir`` (m from each sensor, ``inf``: nothing).

    Parameters
    ----------
    ir : ndarray, shape (n,)
        Infra-red readings, sensor ``i`` at ``angles[i]`` counter-clockwise from the heading.
    angles : ndarray, shape (n,)
    mount_radius : float
        Sensors' distance from the centre (m).
    side : {"left", "right"}
    distance : float
        Set distance from the robot's centre to the wall (m).
    p : RobotParams
    """
    s = 1.0 if side == "right" else -1.0
    n = len(angles)
    # Sensors on the followed side, ordered from back to front.
    rel = np.mod(angles + math.pi, 2 * math.pi) - math.pi  # in (-pi, pi]
    on_side = [i for i in range(n) if 0.05 < -s * rel[i] < math.pi - 0.05]
    on_side.sort(key=lambda i: -s * rel[i], reverse=True)
    hits: list[tuple[float, float] | None] = []
    for i in on_side:
        if math.isfinite(ir[i]):
            r = mount_radius + ir[i]
            hits.append((r * math.cos(angles[i]), r * math.sin(angles[i])))
        else:
            hits.append(None)
    slopes = []
    for a, b in itertools.pairwise(hits):
        if a is not None and b is not None:
            slopes.append(math.atan2(b[1] - a[1], b[0] - a[0]))
    seen = [h for h in hits if h is not None]
    front = min(
        (mount_radius + ir[i] for i in range(n) if abs(rel[i]) < 0.4 and math.isfinite(ir[i])),
        default=math.inf,
    )
    if front < distance + p.front_margin_m:
        return s * p.max_turn_rad_s  # something ahead: turn away from the wall
    if not seen:
        # Lost the wall: curve towards its side on a circle of radius ~ the set distance.
        return _clip(-s * p.speed_m_s / max(distance, p.radius_m), p.max_turn_rad_s)
    alpha = float(np.median(slopes)) if slopes else 0.0
    ca, sa = math.cos(alpha), math.sin(alpha)
    d = min(abs(ca * hy - sa * hx) for hx, hy in seen)
    return _clip(s * p.gain_distance * (distance - d) + p.gain_angle * alpha, p.max_turn_rad_s)


def follow_route(
    x: float,
    y: float,
    h: float,
    route: NDArray[np.float64],
    progress: float,
    p: RobotParams,
) -> tuple[float, float]:
    """Pure pursuit of a polyline ``route`` (shape ``(k, 2)``); returns ``(omega, progress)``.

    ``progress`` is the arc length along the route of the robot's last projection; the target
    is ``lookahead_m`` further on (the route's end extends straight on beyond its last point).
    """
    seg = np.diff(route, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    # project the robot on the route near the last progress
    best_s, best_d = progress, math.inf
    for k in range(len(lens)):
        if cum[k + 1] < progress - 1.0 or cum[k] > progress + 1.0:
            continue
        u = ((x - route[k, 0]) * seg[k, 0] + (y - route[k, 1]) * seg[k, 1]) / lens[k] ** 2
        u = min(1.0, max(0.0, u))
        qx, qy = route[k, 0] + u * seg[k, 0], route[k, 1] + u * seg[k, 1]
        d = math.hypot(qx - x, qy - y)
        if d < best_d:
            best_d, best_s = d, float(cum[k] + u * lens[k])
    target_s = best_s + p.lookahead_m
    k = int(np.searchsorted(cum, target_s, side="right")) - 1
    k = min(max(k, 0), len(lens) - 1)
    u = (target_s - cum[k]) / lens[k]
    tx, ty = route[k, 0] + u * seg[k, 0], route[k, 1] + u * seg[k, 1]
    eta = math.atan2(ty - y, tx - x) - h
    eta = (eta + math.pi) % (2 * math.pi) - math.pi
    w = 2.0 * p.speed_m_s * math.sin(eta) / p.lookahead_m
    return _clip(w, p.max_turn_rad_s), max(progress, best_s)
