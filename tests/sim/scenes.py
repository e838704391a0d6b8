"""Small hand-built environments for the simulator's tests."""

from __future__ import annotations

from habsom.sim import Environment, parse_environment

HEADER = """
name = "{name}"
[start]
x_m = 0.0
y_m = 1.0
[surfaces.smooth]
critical_angle_deg = {crit}
[surfaces.card]
critical_angle_deg = 40.0
"""


def wall_scene(crit: float = 20.0, *, box: bool = False, name: str = "wall") -> Environment:
    """A long wall along y = 0 (free side y > 0); optionally a low box in front of it."""
    text = (
        HEADER.format(name=name, crit=crit)
        + """
[[walls]]
surface = "smooth"
height_m = 2.5
points = [[-50.0, 0.0], [50.0, 0.0]]
"""
    )
    if box:
        text += """
[[walls]]
surface = "card"
height_m = 0.45
closed = true
feature = "box"
points = [[-0.5, 0.3], [0.5, 0.3], [0.5, 0.6], [-0.5, 0.6]]

[[features]]
name = "box"
kind = "box"
extent = [-0.5, 0.3, 0.5, 0.6]
"""
    return parse_environment(text, source=name)


def corner_scene(crit: float = 20.0) -> Environment:
    """A concave right-angle corner at the origin, walls along +x and +y, free in x, y > 0."""
    text = (
        HEADER.format(name="corner", crit=crit)
        + """
[[walls]]
surface = "smooth"
height_m = 2.5
free_side = "left"
points = [[0.0, 10.0], [0.0, 0.0], [10.0, 0.0]]
"""
    )
    return parse_environment(text, source="corner")


def edge_scene(crit: float = 20.0) -> Environment:
    """A convex edge at the origin: a block occupying x < 0, y < 0 (free space elsewhere)."""
    text = (
        HEADER.format(name="edge", crit=crit)
        + """
[[walls]]
surface = "smooth"
height_m = 2.5
free_side = "left"
points = [[-10.0, 0.0], [0.0, 0.0], [0.0, -10.0]]
"""
    )
    return parse_environment(text, source="edge")
