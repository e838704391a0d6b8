"""Odometry drift: what the robot reports drifts as asked, where it drives does not."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.sim import OdometryDrift, SimulationParameterError, run_trial
from habsom.sim.odometry import dead_reckon

STEP = 0.02  # the default robot's step (0.2 m/s for 0.1 s)


def _straight(m: int, heading: float = 0.0) -> np.ndarray:
    """A path of ``m`` steps straight on along ``heading`` from the origin."""
    s = STEP * np.arange(m + 1)
    return np.column_stack([s * math.cos(heading), s * math.sin(heading), np.full(m + 1, heading)])


def test_a_drifting_trial_drives_senses_and_presents_as_without_drift() -> None:
    plain = run_trial("A", seed=4, length_m=3.0)
    drift = run_trial(
        "A",
        seed=4,
        length_m=3.0,
        drift=OdometryDrift(scale=0.05, heading_rad_per_m=0.02, noise=0.01, heading_noise_rad=1e-3),
    )
    np.testing.assert_array_equal(drift.path, plain.path)
    np.testing.assert_array_equal(drift.ranges, plain.ranges)
    np.testing.assert_array_equal(drift.distance_m, plain.distance_m)
    assert drift.labels == plain.labels
    assert plain.odometry is None and drift.odometry is not None
    np.testing.assert_array_equal(plain.odometry_distance_m, plain.distance_m)
    assert not np.allclose(drift.odometry_distance_m, drift.distance_m)


@pytest.mark.parametrize("scale", [-0.1, 0.0, 0.05])
def test_reported_distance_is_true_distance_times_one_plus_scale(scale: float) -> None:
    t = run_trial("A", seed=1, length_m=4.0, drift=OdometryDrift(scale=scale))
    assert t.odometry is not None
    np.testing.assert_allclose(t.odometry.distance_m, t.distance_m * (1 + scale), rtol=1e-12)
    # No heading error: the heading is the true one, the displacement from the start scaled.
    np.testing.assert_allclose(t.odometry.heading_rad, t.heading_rad, atol=1e-12)
    x0, y0 = t.path[0, :2]
    np.testing.assert_allclose(t.odometry.x_m - x0, (1 + scale) * (t.x_m - x0), atol=1e-9)
    np.testing.assert_allclose(t.odometry.y_m - y0, (1 + scale) * (t.y_m - y0), atol=1e-9)


def test_heading_error_grows_with_distance_and_bends_a_straight_path() -> None:
    rate = 0.1  # rad per metre
    odo = dead_reckon(_straight(500), STEP, 5, OdometryDrift(heading_rad_per_m=rate))
    s = STEP * np.arange(5, 501, 5)
    np.testing.assert_allclose(odo.distance_m, s, rtol=1e-12)
    np.testing.assert_allclose(odo.heading_rad, rate * s, atol=1e-12)
    # A straight drive read with a constant turn of rate per metre: an arc of radius 1/rate.
    np.testing.assert_allclose(odo.x_m, np.sin(rate * s) / rate, atol=1e-6)
    np.testing.assert_allclose(odo.y_m, (1 - np.cos(rate * s)) / rate, atol=1e-6)


def test_random_parts_are_seeded_and_centred() -> None:
    path = _straight(20_000)
    a = dead_reckon(path, STEP, 10, OdometryDrift(noise=0.05, heading_noise_rad=0.01, seed=3))
    b = dead_reckon(path, STEP, 10, OdometryDrift(noise=0.05, heading_noise_rad=0.01, seed=3))
    c = dead_reckon(path, STEP, 10, OdometryDrift(noise=0.05, heading_noise_rad=0.01, seed=4))
    np.testing.assert_array_equal(a.distance_m, b.distance_m)
    np.testing.assert_array_equal(a.heading_rad, b.heading_rad)
    assert not np.array_equal(a.distance_m, c.distance_m)
    # 20,000 steps of 5% relative noise: the total is off by about 0.05 * sqrt(20000) steps.
    true = STEP * 20_000
    spread = 0.05 * STEP * math.sqrt(20_000)
    assert abs(a.distance_m[-1] - true) < 5 * spread
    assert abs(a.heading_rad[-1]) < 5 * 0.01 * math.sqrt(20_000)
    assert not np.allclose(a.heading_rad, 0.0)


@settings(max_examples=40, deadline=None)
@given(
    scale=st.floats(-0.5, 0.5),
    heading=st.floats(-math.pi, math.pi),
    start=st.floats(-math.pi, math.pi),
)
def test_drift_invariants_on_any_straight_path(scale: float, heading: float, start: float) -> None:
    path = _straight(100, start)
    odo = dead_reckon(path, STEP, 4, OdometryDrift(scale=scale, heading_rad_per_m=heading))
    s = STEP * np.arange(4, 101, 4)
    np.testing.assert_allclose(odo.distance_m, s * (1 + scale), rtol=1e-9)
    np.testing.assert_allclose(odo.heading_rad, start + heading * s, atol=1e-9)
    # Each step's reported displacement is the true step's length times 1 + scale.
    xy = np.column_stack([np.concatenate([[0.0], odo.x_m]), np.concatenate([[0.0], odo.y_m])])
    chord = np.hypot(*np.diff(xy, axis=0).T)
    assert (chord <= 4 * STEP * abs(1 + scale) + 1e-12).all()


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("scale", 1.0, r"scale=1.0 must lie in \(-1, 1\)"),
        ("scale", -1.0, r"scale=-1.0 must lie in \(-1, 1\)"),
        ("scale", math.nan, "scale=nan must be a number"),
        ("heading_rad_per_m", 4.0, "heading_rad_per_m=4.0 must lie in"),
        ("noise", -0.1, "noise=-0.1 must lie in"),
        ("noise", 1.0, "noise=1.0 must lie in"),
        ("heading_noise_rad", math.inf, "heading_noise_rad=inf must be a number"),
        ("seed", -1, "seed=-1 must be at least 0"),
        ("seed", 1.5, "seed=1.5 must be an integer"),
        ("scale", "5%", "scale='5%' must be a number"),
    ],
)
def test_nonsense_drift_is_refused_by_name(field: str, value: object, match: str) -> None:
    with pytest.raises(SimulationParameterError, match=match):
        OdometryDrift(**{field: value})  # type: ignore[arg-type]


def test_a_path_that_is_not_whole_scans_is_refused() -> None:
    with pytest.raises(SimulationParameterError, match="whole number of 5-step scans"):
        dead_reckon(_straight(12), STEP, 5, OdometryDrift())
    with pytest.raises(SimulationParameterError, match="whole number"):
        dead_reckon(np.zeros((11, 2)), STEP, 5, OdometryDrift())
