"""The shipped corridors: the wall-follower's tolerance (over 50 seeds in the slow run, the
first 10 in the fast one), and the labels."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from habsom.sim import Trial, load_environment, run_trial

#: The seeds of the documented tolerance (docs/simulator.md); the fast run takes the first
#: :data:`FAST_SEEDS` of them, the slow run all.
SEEDS = 50
FAST_SEEDS = 10
#: Stated tolerance: the robot's centre stays within 5 cm of the set 0.60 m from the wall
#: line (start offsets of up to 3 cm included), over the whole 10 m.
TOLERANCE_M = 0.05


@functools.cache
def trials(name: str, seeds: int = FAST_SEEDS) -> tuple[Trial, ...]:
    env = load_environment(name)
    return tuple(run_trial(env, seed=s) for s in range(seeds))


def follows_its_wall(name: str, seeds: int) -> None:
    set_distance = load_environment(name).behaviour.distance_m
    for t in trials(name, seeds):
        assert t.distance_m[-1] == pytest.approx(10.0)
        deviation = np.abs(t.path[:, 1] - set_distance)  # the followed wall is y = 0
        assert deviation.max() <= TOLERANCE_M, (t.seed, deviation.max())
        assert t.min_clearance_m > 0.25, t.seed  # the body never comes near a wall
        assert np.all(np.abs(np.diff(t.path[:, 2])) < 0.05)  # smooth: no sharp turns


def keeps_clear_on_the_route(seeds: int) -> None:
    for t in trials("control", seeds):
        assert not t.collided and t.min_clearance_m > 0.25
        assert t.path[:, 1].max() > 2.5  # out into the open space
        assert t.path[-1, 1] < 0.8  # and back to the wall


@pytest.mark.parametrize("name", ["A", "B", "A*"])
def test_wall_follower_keeps_its_distance_and_never_touches(name: str) -> None:
    follows_its_wall(name, FAST_SEEDS)


def test_control_route_never_touches() -> None:
    keeps_clear_on_the_route(FAST_SEEDS)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["A", "B", "A*", "control"])
def test_the_documented_tolerance_holds_over_every_seed(name: str) -> None:
    if name == "control":
        keeps_clear_on_the_route(SEEDS)
    else:
        follows_its_wall(name, SEEDS)


@pytest.mark.parametrize("name", ["A", "B", "A*"])
def test_every_door_and_crack_shows_in_the_labels_of_scans_passing_it(name: str) -> None:
    env = load_environment(name)
    for t in trials(name):
        for f in env.feature_list:
            if f.kind not in ("door", "crack", "open_door"):
                continue
            passing = (t.x_m >= f.extent[0] - 0.3) & (t.x_m <= f.extent[2] + 0.3)
            assert passing.any()
            labelled = [f.name in lab for lab, p in zip(t.labels, passing, strict=True) if p]
            assert sum(labelled) >= 2, (name, f.name, t.seed)


def test_box_is_never_heard_by_the_sonars() -> None:
    for t in trials("A*"):
        assert all("box" not in lab for lab in t.labels)


def test_b_doors_differ_from_a_doors() -> None:
    """Doors inset further change the readings while passing them (the paper's B)."""
    a, b = trials("A")[0], trials("B")[0]
    door = (a.x_m > 3.6) & (a.x_m < 4.3)  # alongside door_1, the right sonar faces the door
    assert np.mean(b.ranges[door, 12]) - np.mean(a.ranges[door, 12]) == pytest.approx(0.1, abs=0.03)
