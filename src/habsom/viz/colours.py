"""The one colour table of habsom's figures: features by kind, surfaces, the route."""

from __future__ import annotations

__all__ = ["CONE", "FEATURE_COLOURS", "OTHER_FEATURE", "ROUTE", "SURFACE_COLOURS", "feature_colour"]

#: Feature kinds (as in the environment files) -> colour, the same in every figure.
FEATURE_COLOURS = {
    "door": "#8c510a",
    "open_door": "#1b9e77",
    "crack": "#222222",
    "box": "#7570b3",
}
#: A feature of a kind not in :data:`FEATURE_COLOURS`.
OTHER_FEATURE = "#e7298a"
#: Wall surfaces, in the order an environment declares them.
SURFACE_COLOURS = ["0.25", "#8b5a2b", "#c8a165", "#4a7bb7", "#7a4ab7"]
#: The robot's route and start.
ROUTE = "#2980b9"
#: Sonar cones out to their readings.
CONE = "#f39c12"


def feature_colour(kind: str) -> str:
    """The colour of a feature kind."""
    return FEATURE_COLOURS.get(kind, OTHER_FEATURE)
