"""Sectors, ring assembly and resampling, presentation by distance, time bases."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from habsom.errors import InputError
from habsom.io import ScanLog, present
from habsom.io.rings import assemble_rings, resample_ring, ring_angles, sectors
from habsom.timebase import from_presentations, to_presentations


def test_sectors_invalid_readings_are_no_echo() -> None:
    r = np.array([0.0, np.inf, np.nan, 0.05, 6.0, 2.0, 1.0, -1.0])
    out = sectors(r, 4, range_min=0.1, range_max=5.0)
    assert out.tolist() == [np.inf, np.inf, 2.0, 1.0]


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 20), st.integers(0, 50), st.integers(0, 2**31))
def test_sectors_is_nearest_valid_per_group(n: int, extra: int, seed: int) -> None:
    m = n + extra
    r = np.random.default_rng(seed).uniform(0.0, 6.0, m)
    out = sectors(r, n, range_min=0.5, range_max=5.0)
    j = np.arange(m) * n // m
    for k in range(n):
        v = r[(j == k) & (r >= 0.5) & (r <= 5.0)]
        assert out[k] == (v.min() if v.size else np.inf)


def test_resample_same_ring_is_identity_and_rotation_moves_it() -> None:
    X = np.random.default_rng(0).random((5, 24))
    a = ring_angles(24, clockwise=True)
    np.testing.assert_allclose(resample_ring(X, a, 24, start=0.0), X)
    half = resample_ring(X, ring_angles(24), 12)
    np.testing.assert_allclose(half, X[:, ::2])


def test_assemble_rings_needs_every_channel() -> None:
    with pytest.raises(InputError):
        assemble_rings([], [], [])
    rings, t, ch = assemble_rings([1, 2, 3], ["s10", "s9", "s10"], [1.0, 2.0, 3.0])
    assert ch == ["s9", "s10"] and rings.tolist() == [[2.0, 1.0]] and t.tolist() == [2]


def test_present_by_distance_averages_between_marks() -> None:
    xy = np.column_stack([np.linspace(0, 0.5, 11), np.zeros(11)])  # 5 cm a scan
    X = np.arange(11.0)[:, None]
    p = present(X, ScanLog(X, "inputs", xy=xy), every_m=0.1)
    assert p.index.tolist() == [0, 2, 4, 6, 8, 10]
    assert p.inputs[:, 0].tolist() == [0.0, 1.5, 3.5, 5.5, 7.5, 9.5]
    with pytest.raises(InputError, match="odometry"):
        present(X, ScanLog(X, "inputs"), every_m=0.1)


def test_time_base_round_trip() -> None:
    assert to_presentations(3.0, "second", rate=9.0) == 27.0
    assert from_presentations(27.0, "second", rate=9.0) == 3.0
    assert to_presentations(5.0, "presentation") == 5.0
    with pytest.raises(ValueError, match="rate"):
        to_presentations(1.0, "second")
