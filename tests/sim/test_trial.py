"""Trials: shapes, preprocessing, seeding, the filter hook and bad parameters."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import habsom
from habsom.sim import (
    SimulationParameterError,
    SonarModel,
    load_environment,
    read_trial_csv,
    run_trial,
    write_trial_csv,
)


def test_trial_shapes_and_preprocessing() -> None:
    t = run_trial("A", seed=3)
    assert len(t) == 100
    np.testing.assert_allclose(t.distance_m, np.arange(1, 101) * 0.1, atol=1e-9)
    assert t.ranges.shape == t.inputs.shape == (100, 16)
    assert t.ranges.min() >= SonarModel().min_range_m and t.ranges.max() <= 4.0
    np.testing.assert_array_equal(t.inputs, habsom.ranges_to_inputs(t.ranges))
    assert len(t.labels) == 100 and t.novelty is None
    assert t.path.shape == (501, 3)
    # in a corridor the left and right walls echo on the side sonars (4 left, 12 right)
    assert np.all(t.ranges[:, 12] < 0.5) and np.all(t.ranges[:, 4] < 1.2)


def test_same_seed_same_trial_bit_for_bit() -> None:
    env = load_environment("A*")
    t1, t2 = run_trial(env, seed=11), run_trial(env, seed=11)
    for name in ("distance_m", "x_m", "y_m", "heading_rad", "ranges", "inputs", "path"):
        assert np.array_equal(getattr(t1, name), getattr(t2, name)), name
    assert t1.labels == t2.labels
    t3 = run_trial(env, seed=12)
    assert not np.array_equal(t1.ranges, t3.ranges)
    assert t1.x_m[0] != t3.x_m[0]  # the start offset moves with the seed


def test_noise_free_trial_is_smooth() -> None:
    t = run_trial("B", seed=0, noise_m=0.0, length_m=1.0)
    assert len(t) == 10
    assert np.all(np.abs(np.diff(t.ranges[:, 12])) < 0.01)  # a plain wall on the right


def test_filter_hook_matches_feeding_it_by_hand() -> None:
    f1 = habsom.NoveltyFilter(16, seed=5)
    f2 = f1.copy()
    t = run_trial("A", seed=1, filt=f1, learn=True, forget=False)
    assert t.novelty is not None
    expected = [f2.step(v, learn=True, forget=False) for v in t.inputs]
    np.testing.assert_array_equal(t.novelty, expected)
    frozen = f1.copy()
    t2 = run_trial("A", seed=1, filt=f1, learn=False)
    assert t2.novelty is not None and np.array_equal(f1.weights, frozen.weights)
    # the second pass is far less novel than the first
    assert t2.novelty.mean() < t.novelty.mean()


def test_csv_round_trip(tmp_path: Path) -> None:
    t = run_trial("A", seed=2)
    p = tmp_path / "trial.csv"
    write_trial_csv(t, p)
    back = read_trial_csv(p)
    np.testing.assert_array_equal(back.ranges, t.ranges)
    np.testing.assert_array_equal(back.x_m, t.x_m)
    assert back.labels == t.labels


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"length_m": 0.0}, "length_m"),
        ({"spacing_m": -1.0}, "spacing_m"),
        ({"spacing_m": 0.001}, "shorter than one step"),
        ({"filt": habsom.NoveltyFilter(8, seed=0)}, "8 inputs"),
        ({"max_range": float("nan")}, "max_range"),
    ],
)
def test_bad_parameters(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(SimulationParameterError, match=message):
        run_trial("A", seed=0, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rays": 0},
        {"beam_width_deg": 0.0},
        {"min_range_m": 7.0},
        {"noise_m": -0.1},
        {"echo_model": "loud"},
    ],
)
def test_bad_sonar_model(kwargs: dict[str, object]) -> None:
    with pytest.raises(SimulationParameterError, match=next(iter(kwargs))):
        SonarModel(**kwargs)  # type: ignore[arg-type]
