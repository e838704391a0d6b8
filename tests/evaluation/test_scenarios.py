"""Every scenario's labels against the geometry that makes them, and reproducible by seed."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.evaluation.errors import ScenarioUnavailableError
from habsom.evaluation.scenarios import (
    OBSERVABLE_M,
    SCENARIOS,
    Injection,
    Post,
    build_scenario,
    draw_posts,
    inject_obstacles,
    load_object_environment,
    match_windows,
    novel_features,
    place_posts,
    scenario_seed,
)
from habsom.preprocessing import ranges_to_inputs
from habsom.sim import load_environment, replay_trial, run_trial

SONAR_RANGE = 4.0  # the paper's threshold: nothing farther reaches the inputs
RADIUS = 0.26  # the robot's body (sonars sit on its rim)


def _rect_distance(x: np.ndarray, y: np.ndarray, extent: tuple[float, ...]) -> np.ndarray:
    x0, y0, x1, y1 = extent
    dx = np.maximum(np.maximum(x0 - x, 0), x - x1)
    dy = np.maximum(np.maximum(y0 - y, 0), y - y1)
    return np.asarray(np.hypot(dx, dy))


def _labelled_trial(name: str, learned: str, tested: object, seed: int, index: int):  # type: ignore[no-untyped-def]
    """A scenario's test pass, its twin, its echo labels (a new feature in the pass, a gone
    one in the twin) and the features changed."""
    env, learn_env = tested, load_environment(learned)
    new, gone = novel_features(learn_env, env), novel_features(env, learn_env)
    t = run_trial(env, seed=scenario_seed(seed, f"{name}/test", index))  # type: ignore[arg-type]
    twin = replay_trial(learn_env, t)
    labels = np.array(
        [bool(new & set(a) or gone & set(b)) for a, b in zip(t.labels, twin.labels, strict=True)]
    )
    return t, twin, labels, new, gone, learn_env


@pytest.mark.parametrize(
    ("name", "tested", "feature", "beside_x"),
    [
        ("object", "A+object", "object", (4.55, 4.95)),
        ("door", "A*", "door_2", (7.1, 7.8)),
        ("corridor", "B", "door_1", (3.6, 4.3)),
    ],
)
def test_sim_labels_follow_the_geometry(
    name: str, tested: str, feature: str, beside_x: tuple[float, float]
) -> None:
    env = load_object_environment() if tested == "A+object" else load_environment(tested)
    sc = build_scenario(name, 3)
    t0, twin, labels0, new, gone, learn_env = _labelled_trial(name, "A", env, 3, 0)
    n = len(labels0)
    # The scenario's first test pass is this trial, its twin the same path in A.
    assert sc.echo_labels is not None and sc.twin is not None
    np.testing.assert_array_equal(sc.echo_labels[:n], labels0)
    np.testing.assert_array_equal(sc.test[:n], t0.inputs)
    np.testing.assert_array_equal(sc.twin[:n], twin.inputs)
    # Observable labels: a reading moved by more than 5 cm, which only a changed feature does.
    moved = np.abs(t0.ranges - twin.ranges).max(axis=1)
    np.testing.assert_array_equal(sc.labels[:n], moved > OBSERVABLE_M)
    assert not (sc.labels & ~sc.echo_labels).any()
    assert feature in new
    # A labelled scan has a changed feature within reach of a sonar on the robot's rim.
    extents = [f.extent for f in env.feature_list if f.name in new]
    extents += [f.extent for f in learn_env.feature_list if f.name in gone]
    near = np.min([_rect_distance(t0.x_m, t0.y_m, e) for e in extents], axis=0)
    assert labels0.any()
    assert (near[labels0] <= SONAR_RANGE + RADIUS).all()
    # Beside the feature a side sonar faces it squarely: every such scan is labelled, both ways.
    beside = (t0.x_m >= beside_x[0]) & (t0.x_m <= beside_x[1])
    assert beside.sum() >= 3
    assert labels0[beside].all() and sc.labels[:n][beside].all()
    # Far from every changed feature nothing is labelled.
    assert not labels0[near > SONAR_RANGE + RADIUS].any()


def test_gone_scenarios_learn_the_feature_and_test_without_it() -> None:
    sc = build_scenario("object-gone", 0, quick=True)
    plain = run_trial("A", seed=scenario_seed(0, "object-gone/test", 0))
    boxed = run_trial(load_object_environment(), seed=scenario_seed(0, "object-gone/learn", 0))
    np.testing.assert_array_equal(sc.test, plain.inputs)  # the test pass: A, no box
    np.testing.assert_array_equal(sc.learn[: len(boxed)], boxed.inputs)  # learning: the box
    assert sc.twin is not None and sc.echo_labels is not None
    # Labelled where the box would have been seen: the twin (with it) differs there only.
    moved = np.abs(sc.twin - sc.test).max(axis=1) * SONAR_RANGE
    np.testing.assert_array_equal(sc.labels, moved > OBSERVABLE_M)
    assert 0 < sc.labels.sum() < len(sc.labels)
    assert (moved[~sc.labels] <= OBSERVABLE_M).all()
    assert "object gone" in sc.label_source


def test_uci_gone_moves_the_posts_into_the_learning_laps() -> None:
    added = build_scenario("uci", 0, quick=True)
    gone = build_scenario("uci-gone", 0, quick=True)
    assert added.twin is not None and gone.twin is not None
    # The test lap is the plain log, the twin the lap with the posts.
    np.testing.assert_array_equal(gone.test, added.twin)
    np.testing.assert_array_equal(gone.labels, (gone.twin != gone.test).any(axis=1))
    plain_learn = build_scenario("uci", 0, quick=True).learn
    changed = (gone.learn != plain_learn).any(axis=1)
    # Posts only shorten ranges (inputs rise), in every learning lap.
    assert (gone.learn >= plain_learn).all()
    bounds = [*gone.learn_segments, len(gone.learn)]
    assert all(changed[a:b].any() for a, b in itertools.pairwise(bounds))


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    lengths=st.lists(st.integers(2, 8), min_size=1, max_size=4),
    runs=st.integers(1, 3),
)
def test_matched_windows_stay_in_one_run_and_never_overlap(
    seed: int, lengths: list[int], runs: int
) -> None:
    rng = np.random.default_rng(seed)
    learn = rng.uniform(size=(100 * runs, 3))  # room: no run too cut up for a post
    test = rng.uniform(size=(60, 3))
    posts, pos = [], 0
    for n in lengths:
        posts.append(Post(pos, pos + n, 1.0, 0.4))
        pos += n + 2
    segments = tuple(range(0, 100 * runs, 100))
    out = match_windows(learn, test, posts, segments)
    assert len(out) == len(posts) * runs
    assert sorted(b.stop - b.start for b in out) == sorted(lengths * runs)
    taken = np.zeros(len(learn), dtype=int)
    for p in out:
        taken[p.start : p.stop] += 1
        assert p.start // 100 == (p.stop - 1) // 100  # inside one run
    assert taken.max() <= 1
    # A test window copied from the learning phase is found where it was copied from.
    exact = match_windows(learn, learn[7:30], [Post(3, 9, -1.0, 0.5)], (0,))
    assert [(p.start, p.stop, p.side) for p in exact] == [(10, 16, -1.0)]


def test_posts_drawn_then_placed_are_the_injection() -> None:
    rng = np.random.default_rng(2)
    ranges = rng.uniform(0.5, 5.0, size=(400, 16))
    angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    inj = Injection(events=3, window=(10, 30))
    new, labels, windows = inject_obstacles(ranges, angles, 5, inj)
    posts = draw_posts(len(ranges), 5, inj)
    again, lab2 = place_posts(ranges, angles, posts, inj)
    np.testing.assert_array_equal(again, new)
    np.testing.assert_array_equal(lab2, labels)
    assert [(p.start, p.stop) for p in posts] == windows
    with pytest.raises(ValueError, match="outside"):
        place_posts(ranges, angles, [Post(390, 410, 1.0, 0.4)], inj)


def test_novel_features_compare_geometry_not_names() -> None:
    a = load_environment("A")
    assert novel_features(a, load_environment("B")) == {"door_1", "door_2", "door_3", "door_4"}
    assert novel_features(a, load_object_environment()) == {"object"}
    assert novel_features(a, a) == frozenset()


def test_a_plus_object_is_a_plus_one_box() -> None:
    a, ao = load_environment("A"), load_object_environment()
    assert ao.name == "A+object"
    assert [f.name for f in ao.feature_list if f not in a.feature_list] == ["object"]
    assert len(ao.walls) == len(a.walls) + 1
    assert not run_trial(ao, seed=0).collided  # the robot passes it


def test_injection_labels_are_exactly_the_changed_scans() -> None:
    rng = np.random.default_rng(1)
    ranges = rng.uniform(0.5, 5.0, size=(600, 24))
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    inj = Injection(events=5, window=(10, 30))
    new, labels, windows = inject_obstacles(ranges, angles, 7, inj)
    changed = ranges_to_inputs(new, 4.0) != ranges_to_inputs(ranges, 4.0)
    np.testing.assert_array_equal(labels, changed.any(axis=1))
    # Nothing outside the windows changes; windows do not overlap.
    inside = np.zeros(600, dtype=bool)
    for a, b in windows:
        assert 10 <= b - a <= 30
        inside[a:b] = True
    assert sum(b - a for a, b in windows) == inside.sum()
    np.testing.assert_array_equal(new[~inside], ranges[~inside])
    # Readings only shorten, each by at least clear_m.
    diff = ranges - new
    assert (diff >= 0).all()
    assert (diff[diff > 0] >= inj.clear_m - 1e-12).all()
    # Same seed, same obstacles; another seed, others.
    again, _, win2 = inject_obstacles(ranges, angles, 7, inj)
    np.testing.assert_array_equal(again, new)
    assert win2 == windows
    assert inject_obstacles(ranges, angles, 8, inj)[2] != windows


def test_injected_post_is_seen_abeam_at_mid_window() -> None:
    ranges = np.full((300, 24), 5.0)  # open space: no echo anywhere
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    inj = Injection(events=1, window=(41, 41), half_beam=math.radians(7.5))
    new, labels, [(a, b)] = inject_obstacles(ranges, angles, 0, inj)
    assert labels[a:b].all() and not labels[:a].any() and not labels[b:].any()
    mid = new[(a + b) // 2]
    seen = np.flatnonzero(mid < 5.0)
    centre = np.degrees(np.angle(np.exp(1j * angles[seen]).mean())) % 360
    # Abeam: the post is centred at 90 (left) or 270 (right) degrees, at its lateral distance.
    assert min(abs(centre - 90), abs(centre - 270)) < 8
    assert inj.lateral_m[0] - inj.radius_m <= mid[seen].min() <= inj.lateral_m[1]


@pytest.mark.parametrize("name", ["uci", "laser"])
def test_real_scenarios_label_only_injected_scans(name: str) -> None:
    sc = build_scenario(name, 0)
    assert sc.position_unit == "scan"
    assert 0 < sc.labels.mean() < 0.5
    assert sc.learn.shape[1] == sc.test.shape[1] == (24 if name == "uci" else 16)
    assert (sc.learn >= 0).all() and (sc.learn <= 1).all()
    again = build_scenario(name, 0)
    np.testing.assert_array_equal(again.test, sc.test)
    other = build_scenario(name, 1)
    assert not np.array_equal(other.labels, sc.labels)


def test_missing_data_is_unavailable_not_a_crash(tmp_path: Path) -> None:
    with pytest.raises(ScenarioUnavailableError, match="not found"):
        build_scenario("uci", 0, data=tmp_path)
    with pytest.raises(ValueError, match="unknown scenario"):
        build_scenario("moon", 0)


def test_events_merge_short_gaps_and_split_at_segments() -> None:
    sc = build_scenario("object", 0, quick=True)
    for a, b in sc.events():
        assert sc.labels[a] and sc.labels[b - 1]
    assert sum(sc.labels[a:b].sum() for a, b in sc.events()) == sc.labels.sum()
    assert set(SCENARIOS) == {
        "object",
        "door",
        "corridor",
        "uci",
        "laser",
        "object-gone",
        "door-closes",
        "uci-gone",
        "laser-gone",
        "object-drift",
        "door-drift",
        "object-gone-drift",
        "door-closes-drift",
    }
