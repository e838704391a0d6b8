"""The experiment protocol on the synthetic corridor (short passes, small maps)."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest

from habsom.experiments.protocol import EXPERIMENTS, run_seed, trial_seed
from habsom.experiments.runner import run_seeds
from habsom.experiments.variants import ABLATIONS, VARIANTS, Variant, get
from tests.experiments.synthetic import source as synthetic

short = partial(synthetic, length_m=4.0)
PAPER = VARIANTS["paper"]


def test_trial_sequences() -> None:
    (r,) = run_seed(0, short, [PAPER], n_learning=2, rows=4, cols=4)
    names = {k: [t.name for t in v] for k, v in r.experiments.items()}
    assert list(names) == list(EXPERIMENTS)
    assert names["exp1"] == ["L1", "N1", "L2", "N2", "B"]
    assert names["control"] == ["C1", "C2", "B"]
    assert names["exp2a/state"] == ["N0", "L1", "N1", "L2", "N2"]
    envs = [t.env for t in r.experiments["exp2a/weights"]]
    assert envs == ["A", "A*", "A", "A*", "A"]
    assert [t.env for t in r.experiments["exp2b/state"]] == ["A", "B", "A", "B", "A"]
    assert [t.learn for t in r.experiments["exp1"]] == [True, False, True, False, False]
    # forgetting: off in Experiment 1 (the paper), on in Experiment 2's learning trials
    assert not any(t.forget for t in r.experiments["exp1"])
    assert all(t.forget == t.learn for t in r.experiments["exp2b/weights"])


def test_same_seed_same_numbers_and_seeds_differ() -> None:
    a = run_seed(3, short, [PAPER], n_learning=1, rows=4, cols=4)[0]
    b = run_seed(3, short, [PAPER], n_learning=1, rows=4, cols=4)[0]
    c = run_seed(4, short, [PAPER], n_learning=1, rows=4, cols=4)[0]
    for k in EXPERIMENTS:
        for ta, tb, tc in zip(a.experiments[k], b.experiments[k], c.experiments[k], strict=True):
            assert np.array_equal(ta.novelty, tb.novelty)
            assert np.array_equal(ta.winners, tb.winners)
            assert not np.array_equal(ta.winners, tc.winners)
    assert trial_seed(0, "exp1", 0) != trial_seed(0, "exp1", 1) != trial_seed(1, "exp1", 0)


def test_readings_of_experiment_two() -> None:
    (r,) = run_seed(1, short, [PAPER], n_learning=2, rows=5, cols=5)
    # weights only: every efficacy back at y0, so the first non-learning trial reads 1 everywhere
    assert np.all(r.experiments["exp2a/weights"][0].novelty == 1.0)
    # whole state: the same scans read through Experiment 1's habituated efficacies
    assert r.experiments["exp2a/state"][0].novelty.mean() < 0.5
    # both start from Experiment 1's weights: the same winners on N0
    assert np.array_equal(
        r.experiments["exp2a/weights"][0].winners, r.experiments["exp2a/state"][0].winners
    )


def test_non_learning_trials_change_nothing() -> None:
    (r,) = run_seed(2, short, [PAPER], n_learning=2, rows=4, cols=4)
    e = r.experiments["exp1"]
    # N2 follows L2 with no learning in between, and the B trial follows N2: the B pass read
    # through the same filter as N2, so learning must not have happened in N2.
    assert not e[3].learn
    assert np.array_equal(r.weights_after_exp1.shape, (4, 4, 16))


def test_variants_share_passes_and_initial_weights() -> None:
    nb = VARIANTS["eta-nb"]
    rp, rn = run_seed(5, short, [PAPER, nb], n_learning=1, rows=4, cols=4)
    # the first scan of L1 meets the same untouched map: same winner, novelty 1
    t_p, t_n = rp.experiments["exp1"][0], rn.experiments["exp1"][0]
    assert t_p.winners[0] == t_n.winners[0]
    assert t_p.novelty[0] == t_n.novelty[0] == 1.0
    assert t_p.labels == t_n.labels
    assert not np.array_equal(t_p.novelty, t_n.novelty)  # the variant does change the learning


def test_radius_schedule_and_exp1_forgetting() -> None:
    shrink = VARIANTS["shrink"]
    assert shrink.radius_for(0) == 1 and shrink.radius_for(1) == 0 and shrink.radius_for(9) == 0
    assert PAPER.radius_for(0) is None
    (r,) = run_seed(0, short, [ABLATIONS["exp1-forget-on"]], n_learning=1, rows=4, cols=4)
    assert r.experiments["exp1"][0].forget
    custom = Variant("only-winner", "radius 0", radius_schedule=(0,))
    (a,) = run_seed(0, short, [custom], n_learning=1, rows=4, cols=4)
    (b,) = run_seed(
        0, short, [Variant("r0", "r0", params={"radius": 0})], n_learning=1, rows=4, cols=4
    )
    assert np.array_equal(a.experiments["exp1"][0].novelty, b.experiments["exp1"][0].novelty)


def test_run_seeds_parallel_equals_serial() -> None:
    vs = [PAPER, VARIANTS["per-metre"]]
    one = run_seeds([0, 1, 2], short, vs, workers=1, n_learning=1)
    two = run_seeds([0, 1, 2], short, vs, workers=2, n_learning=1)
    assert list(one) == ["paper", "per-metre"]
    for name in one:
        assert [r.seed for r in two[name]] == [0, 1, 2]
        for ra, rb in zip(one[name], two[name], strict=True):
            for k in EXPERIMENTS:
                for ta, tb in zip(ra.experiments[k], rb.experiments[k], strict=True):
                    assert np.array_equal(ta.novelty, tb.novelty)


def test_unknown_variant_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown variant 'nope'"):
        get("nope")
    assert get("s-equals-d").params["stimulus"] == "distance"


def test_reproduce_writes_the_schema(tmp_path: object) -> None:
    import json
    from pathlib import Path

    from habsom.experiments.claims import CLAIM_IDS
    from habsom.experiments.runner import reproduce

    out = Path(str(tmp_path))
    r = reproduce(seeds=2, out=out, workers=1, source=short, n_learning=1, figures=False)
    s = json.loads((out / "summary.json").read_text())
    assert set(s) == {"variant", "seeds", "elapsed_s", "claims"}
    assert s["variant"] == "paper" and s["seeds"] == 2 and s["elapsed_s"] > 0
    assert [c["id"] for c in s["claims"]] == list(CLAIM_IDS)
    for c in s["claims"]:
        assert set(c) == {"id", "claim", "measured", "threshold", "passed", "fraction_of_seeds"}
        assert isinstance(c["passed"], bool) and 0 <= c["fraction_of_seeds"] <= 1
    assert s["claims"][0]["passed"]  # fig1-recovery does not depend on the corridor
    report = (out / "REPORT.md").read_text()
    assert "`e2-door-learned:state`" in report and "reproduced" in report
    assert set(r.claims) >= {"paper", "per-metre", "exp1-forget-on", "s-equals-d"}
    v = reproduce(seeds=1, out=out / "v", workers=1, source=short, n_learning=1, figures=False)
    assert v.variant == "paper"
    with pytest.raises(ValueError, match="unknown variant"):
        reproduce(seeds=1, out=out, variant="nope", source=short, figures=False)


def test_on_the_simulator() -> None:
    pytest.importorskip("habsom.sim")
    from habsom.experiments.trials import sim_source

    (r,) = run_seed(0, sim_source, [PAPER], n_learning=1)
    l1, n1, b = r.experiments["exp1"]
    assert l1.env == "A" and b.env == "B"
    assert l1.novelty.shape == (100,) and l1.novelty[0] == 1.0
    assert "crack" in l1.kinds and any("crack" in lab for lab in l1.labels)
    # the non-learning trial reads the map left by L1: mostly familiar
    assert n1.novelty.mean() < l1.novelty.mean()
    lt = r.experiments["exp2a/state"][1]
    assert lt.env == "A*" and "open_door" in lt.kinds.values()


def test_progress_reports_every_seed_in_order() -> None:
    from habsom.experiments.runner import run_seeds
    from habsom.experiments.variants import PAPER

    calls: list[tuple[int, int]] = []
    run_seeds([0, 1, 2], short, [PAPER], progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
