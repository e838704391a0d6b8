"""The experiments take any model through the protocol: the GWR variant."""

from __future__ import annotations

from functools import partial

import numpy as np

from habsom.experiments.claims import evaluate
from habsom.experiments.model_evidence import fresh_share, measure, model_section
from habsom.experiments.protocol import EXPERIMENTS, SeedResult, run_seed
from habsom.experiments.variants import MODEL_VARIANTS, VARIANTS, combine, get
from habsom.models.gwr import GrowingNoveltyFilter
from tests.experiments.synthetic import source as synthetic

short = partial(synthetic, length_m=4.0)


def test_gwr_variant_runs_every_experiment_on_the_same_passes() -> None:
    gwr = get("gwr")
    assert gwr.model == "gwr" and gwr is MODEL_VARIANTS["gwr"]
    rp, rg = run_seed(3, short, [VARIANTS["paper"], gwr], n_learning=2, rows=4, cols=4)
    assert list(rg.experiments) == list(EXPERIMENTS)
    for k in EXPERIMENTS:
        for tp, tg in zip(rp.experiments[k], rg.experiments[k], strict=True):
            assert tp.name == tg.name and tp.labels == tg.labels  # paired: the same scans
    # a GWR starts from two nodes and grows; the first scan meets a fresh node (novelty 1)
    first = rg.experiments["exp1"][0]
    assert first.novelty[0] == 1.0
    assert rg.weights_after_exp1.ndim == 2 and rg.weights_after_exp1.shape[0] > 2
    # the weights reading: every firing counter back at y0 before N0
    assert np.all(rg.experiments["exp2a/weights"][0].novelty == 1.0)
    assert rg.experiments["exp2a/state"][0].novelty.mean() < 1.0


def test_gwr_run_matches_a_model_run_by_hand() -> None:
    """The protocol adds nothing: Experiment 1 is the model's own process over the passes."""
    from habsom.experiments.protocol import trial_seed

    (r,) = run_seed(1, short, [get("gwr")], n_learning=2)
    g = GrowingNoveltyFilter(16, seed=trial_seed(1, "filter", 0))
    for i, t in enumerate(r.experiments["exp1"]):
        p = short(t.env, trial_seed(1, "exp1", i))
        assert np.array_equal(g.process(p.inputs, learn=t.learn, forget=False), t.novelty)


def test_models_do_not_combine() -> None:
    try:
        combine(get("gwr"), VARIANTS["eta-nb"])
    except ValueError as exc:
        assert "different models" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("combining a GWR and a SOM variant must fail")


def test_model_section_follows_the_numbers() -> None:
    names = ["paper", "gwr"]
    rs: dict[str, list[SeedResult]] = {n: [] for n in names}
    for s in (0, 1):
        for n, r in zip(
            names, run_seed(s, synthetic, [get(n) for n in names], n_learning=2), strict=True
        ):
            rs[n].append(r)
    claims = {n: evaluate(rs[n]) for n in names}
    lines = model_section(names, rs, claims, {n: get(n).title for n in names}, "gwr")
    text = "\n".join(lines)
    assert "does `gwr` reproduce Experiment 2?" in text
    fresh = np.median([fresh_share(r) for r in rs["gwr"]])
    assert 0.0 <= fresh <= 1.0
    assert f"{fresh:.0%} of its scans" in text
    assert ("holds." in text) == (fresh >= 0.5)
    q = measure(rs["gwr"][0])
    assert q["units_after_exp1"] == rs["gwr"][0].weights_after_exp1.shape[0]
