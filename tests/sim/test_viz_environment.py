"""The environment picture draws the robot at its own radius and features in the one table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from matplotlib.colors import to_hex

from habsom.sim import load_environment, run_trial
from habsom.sim.robot import RobotParams
from habsom.viz import environment as viz_env
from habsom.viz.colours import feature_colour


def _drawn(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, **kw: Any) -> Any:
    kept: list[Any] = []
    monkeypatch.setattr("habsom.viz.figures.save_figure", lambda fig, path, dpi=0: kept.append(fig))
    env = load_environment("A")
    viz_env.plot_environment(env, tmp_path / "a.png", trial=run_trial(env, seed=0), **kw)
    return kept[0]


@pytest.mark.parametrize("radius", [0.26, 0.4])
def test_robot_circle_has_the_robots_radius(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, radius: float
) -> None:
    fig = _drawn(monkeypatch, tmp_path, robot=RobotParams(radius_m=radius))
    circles = [p for p in fig.axes[0].patches if type(p).__name__ == "Circle"]
    assert circles and all(c.get_radius() == pytest.approx(radius) for c in circles)


def test_feature_boxes_use_the_shared_colours(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    fig = _drawn(monkeypatch, tmp_path)
    faces = {
        to_hex(p.get_edgecolor()) for p in fig.axes[0].patches if type(p).__name__ == "Rectangle"
    }
    assert to_hex(feature_colour("door")) in faces and to_hex(feature_colour("crack")) in faces
