"""The place-aware variant of the reproduction: the paper's filter read at this place."""

from __future__ import annotations

from functools import partial

import numpy as np

from habsom.core.place import PlaceMemory
from habsom.core.place_novelty import combine
from habsom.experiments.protocol import EXPERIMENTS, run_seed, trial_seed
from habsom.experiments.runner import _configurations
from habsom.experiments.variants import PLACE_VARIANTS, VARIANTS, all_variants, get
from habsom.models.som import NoveltyFilter
from tests.experiments.synthetic import source as synthetic

short = partial(synthetic, length_m=4.0)
PLACE = get("place")


def test_the_variant_runs_only_when_asked_for() -> None:
    assert "place" in all_variants() and PLACE.place == "noisy-or"
    assert "place" not in _configurations(get("paper"))  # a reproduction without it: unchanged
    assert next(iter(_configurations(PLACE))) == "place"
    assert all(v.place is None for n, v in all_variants().items() if n not in PLACE_VARIANTS)


def test_same_winners_as_the_paper_and_its_readout_combined_with_the_place() -> None:
    paper, place = run_seed(0, short, [VARIANTS["paper"], PLACE], n_learning=2, rows=4, cols=4)
    for k in EXPERIMENTS:  # the map learns as the paper's: the place only reads
        for a, b in zip(paper.experiments[k], place.experiments[k], strict=True):
            np.testing.assert_array_equal(a.winners, b.winners)
    # Experiment 1 by hand: a memory beside the map, keyed by the distance along each trial
    model = NoveltyFilter(16, rows=4, cols=4, seed=trial_seed(0, "filter", 0))
    memory = PlaceMemory.for_model(model)
    for t in place.experiments["exp1"]:
        p = short(
            t.env, trial_seed(0, "exp1", [x.name for x in place.experiments["exp1"]].index(t.name))
        )
        s, w = model.process(p.inputs, learn=t.learn, forget=False, return_winners=True)
        here = memory.process(w, p.distance_m - p.distance_m[0], learn=t.learn, forget=False)
        np.testing.assert_array_equal(t.novelty, combine("noisy-or", s, here))
    assert not np.array_equal(
        paper.experiments["exp1"][1].novelty, place.experiments["exp1"][1].novelty
    )


def test_the_weights_reading_starts_the_place_synapses_at_rest() -> None:
    (r,) = run_seed(1, short, [PLACE], n_learning=2, rows=4, cols=4)
    # every efficacy at rest, the place synapses too: the first non-learning trial reads 1
    assert np.all(r.experiments["exp2a/weights"][0].novelty == 1.0)
    assert r.experiments["exp2a/state"][0].novelty.mean() < 1.0  # Experiment 1's places kept
