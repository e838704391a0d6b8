"""A trial's twin: the same path and noise driven again, in the same or another environment."""

from __future__ import annotations

import numpy as np
import pytest

from habsom.evaluation.scenarios import load_object_environment
from habsom.sim import SimulationParameterError, replay_trial, run_trial


def test_replay_in_the_same_environment_is_the_trial_bit_for_bit() -> None:
    t = run_trial("A", seed=4, length_m=3.0)
    r = replay_trial("A", t)
    np.testing.assert_array_equal(r.ranges, t.ranges)
    np.testing.assert_array_equal(r.path, t.path)
    assert r.labels == t.labels and r.min_clearance_m == t.min_clearance_m


def test_replay_without_the_box_differs_only_where_the_box_echoed() -> None:
    boxed = run_trial(load_object_environment(), seed=2, length_m=6.0)
    plain = replay_trial("A", boxed)
    np.testing.assert_array_equal(plain.path, boxed.path)  # the same path, not steered
    saw_box = np.array(["object" in lab for lab in boxed.labels])
    moved = (plain.ranges != boxed.ranges).any(axis=1)
    assert saw_box.any() and moved.any()
    assert not (moved & ~saw_box).any()
    # Without the box a sonar reads farther, never nearer.
    assert (plain.ranges >= boxed.ranges).all()


def test_a_trial_without_a_seed_or_with_a_broken_path_has_no_twin() -> None:
    t = run_trial("A", seed=0, length_m=1.0)
    t.seed = None
    with pytest.raises(SimulationParameterError, match="without a seed"):
        replay_trial("A", t)
    t.seed, t.path = 0, t.path[:-1]
    with pytest.raises(SimulationParameterError, match="whole number"):
        replay_trial("A", t)
