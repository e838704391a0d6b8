"""Loading environments: the shipped four, users' files, and clear errors for bad ones."""

from __future__ import annotations

from pathlib import Path

import pytest

from habsom.sim import SHIPPED, EnvironmentFileError, load_environment, parse_environment

MINIMAL = """
name = "mine"
[start]
x_m = 0.0
y_m = 0.6
[surfaces.plaster]
critical_angle_deg = 20.0
[[walls]]
surface = "plaster"
height_m = 2.0
points = [[-5.0, 0.0], [20.0, 0.0]]
"""


@pytest.mark.parametrize("name", list(SHIPPED))
def test_shipped_environments_load(name: str) -> None:
    env = load_environment(name)
    assert env.name == name
    assert env.walls
    assert all(kind for kind in env.features.values())


def test_corridors_share_a_frame_and_feature_names() -> None:
    a, b, a_star = (load_environment(n) for n in ("A", "B", "A*"))
    doors = {f"door_{i}" for i in range(1, 5)}
    assert {n for n, k in a.features.items() if k == "door"} == doors
    assert {n for n, k in b.features.items() if k == "door"} == doors
    assert a.features["crack"] == "crack" and "crack" not in b.features  # B has no crack
    assert a_star.features["door_2"] == "open_door"
    assert a_star.features["box"] == "box"
    fa = {f.name: f for f in a.feature_list}
    fs = {f.name: f for f in a_star.feature_list}
    for name in ("crack", "door_1", "door_3", "door_4"):
        assert fa[name].extent == fs[name].extent
    # B's doors are set further into the walls than A's
    fb = {f.name: f for f in b.feature_list}
    assert fb["door_1"].extent[1] < fa["door_1"].extent[1]


def test_user_file(tmp_path: Path) -> None:
    p = tmp_path / "mine.toml"
    p.write_text(MINIMAL)
    env = load_environment(p)
    assert env.name == "mine" and env.features == {}
    assert env.behaviour.mode == "wall_follow" and env.behaviour.side == "right"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("name = [", "malformed TOML"),
        (MINIMAL.replace('surface = "plaster"', 'surface = "glass"'), "unknown surface 'glass'"),
        (MINIMAL.replace("height_m = 2.0", "height_m = -1.0"), "'height_m'=-1.0 must be >= 0"),
        (MINIMAL.replace("[[-5.0, 0.0], [20.0, 0.0]]", "[[0.0, 0.0]]"), "at least 2"),
        (MINIMAL.replace("[[-5.0, 0.0], [20.0, 0.0]]", "[[0, 0], [0, 0]]"), "repeated point"),
        (MINIMAL.replace("critical_angle_deg = 20.0", "critical_angle_deg = 120.0"), "<= 90"),
        (MINIMAL + '[[features]]\nname = "d"\nkind = "door"\nextent = [1, 2, 0, 3]\n', "extent"),
        ("colour = 1\n" + MINIMAL, "unknown top-level key"),
        (MINIMAL.replace('name = "mine"', ""), "'name' must be a non-empty string"),
        (MINIMAL + '[robot]\nbehaviour = "fly"\n', "behaviour='fly'"),
        (MINIMAL + '[robot]\nbehaviour = "route"\n', "route"),
        (MINIMAL.replace("[[walls]]", "[[walls]]\nfeature = 'ghost'"), "unknown feature 'ghost'"),
    ],
)
def test_bad_files_name_the_problem(text: str, message: str) -> None:
    with pytest.raises(EnvironmentFileError, match=message.replace("[", r"\[")) as info:
        parse_environment(text, source="bad.toml")
    assert str(info.value).startswith("bad.toml")
    assert isinstance(info.value, ValueError)


def test_unknown_name_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(EnvironmentFileError, match="unknown environment 'C'"):
        load_environment("C")
    with pytest.raises(EnvironmentFileError, match="cannot read"):
        load_environment(tmp_path / "absent.toml")
