"""Evidence measures on constructed maps, the figures and the command on small settings."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pytest

from habsom.experiments import evidence as ev
from habsom.experiments.protocol import run_seed
from habsom.experiments.runner import _exp1_columns, _exp2_columns
from habsom.experiments.variants import VARIANTS
from habsom.viz.experiments import on_grid, plot_evidence, plot_experiment, plot_recovery
from tests.experiments.synthetic import source as synthetic

short = partial(synthetic, length_m=8.0)


def test_neighbour_ratio_orders_maps() -> None:
    rng = np.random.default_rng(0)
    unordered = rng.random((6, 6, 4))
    r, c = np.mgrid[0:6, 0:6]
    smooth = np.stack([r / 5, c / 5, r * c / 25, (r + c) / 10], axis=-1).astype(float)
    copies = np.repeat(np.repeat(rng.random((2, 2, 4)), 3, axis=0), 3, axis=1)
    assert 0.85 < ev.neighbour_ratio(unordered) < 1.15
    assert ev.neighbour_ratio(smooth) < 0.6
    assert ev.neighbour_ratio(copies) < ev.neighbour_ratio(smooth)


def test_measures_on_a_synthetic_seed() -> None:
    (r,) = run_seed(0, short, [VARIANTS["paper"]], n_learning=2, rows=6, cols=6)
    q = ev.measure(r)
    assert set(q) == set(ev.EVIDENCE)
    assert 0 <= q["habituated_units"] <= 36
    assert 0.0 <= q["closed_door_shared"] <= 1.0
    assert q["wall_units_N3"] >= 1
    assert ev.first_encounter(r.experiments["exp1"][:1], ["nothing"]) != [0.0]


def test_on_grid_aligns_seeds() -> None:
    (a,) = run_seed(0, short, [VARIANTS["paper"]], n_learning=1, rows=4, cols=4)
    (b,) = run_seed(1, short, [VARIANTS["paper"]], n_learning=1, rows=4, cols=4)
    g = on_grid([a.experiments["exp1"][0], b.experiments["exp1"][0]])
    assert g.shape == (2, 80)
    assert np.array_equal(g[0], a.experiments["exp1"][0].novelty)


def test_figures_are_written(tmp_path: Path) -> None:
    rs = [
        run_seed(s, short, [VARIANTS["paper"]], n_learning=1, rows=5, cols=5)[0] for s in range(3)
    ]
    f1 = tmp_path / "e1.png"
    plot_experiment(f1, _exp1_columns(rs), title="Experiment 1 (test)")
    f2 = tmp_path / "e2.png"
    plot_experiment(f2, _exp2_columns(rs, "state"), title="Experiment 2 (test)")
    f3 = tmp_path / "ev.png"
    plot_evidence(f3, {"paper": [ev.measure(r) for r in rs]})
    f4 = tmp_path / "rec.png"
    assert plot_recovery(f4) == 280
    assert plot_recovery(tmp_path / "rec1000.png", tau=1000.0) > 2500
    for f in (f1, f2, f3, f4):
        assert f.stat().st_size > 10_000
        assert f.read_bytes()[:4] == b"\x89PNG"


def test_command_line(tmp_path: Path) -> None:
    pytest.importorskip("typer")
    from typer.testing import CliRunner

    from habsom.cli.app import app

    res = CliRunner().invoke(app, ["reproduce", "--seeds", "9", "--variant", "nope"])
    assert res.exit_code == 2
    res = CliRunner().invoke(app, ["reproduce", "--seeds", "0"])
    assert res.exit_code == 2


def test_rise_by_rehearsal_splits_units() -> None:
    from dataclasses import replace

    from tests.experiments.test_claims import seed_result

    good = seed_result()
    trials = []
    for t in good.experiments["exp2a/state"]:
        w = np.where(np.array([bool(lab) for lab in t.labels]), 5, 1).astype(np.int64)
        if t.learn:
            w = np.zeros_like(w)  # learning uses unit 0 only: unit 5 is never rehearsed
        trials.append(replace(t, winners=w))
    exps = dict(good.experiments)
    exps["exp2a/state"] = tuple(trials)
    r = replace(good, experiments=exps)
    reh, not_reh = ev.rise_by_rehearsal(r, "exp2a/state", ["door_1"])
    assert np.isnan(reh)
    assert not_reh == pytest.approx(0.6 - 0.2)  # N1 door 0.2, N3 door 0.6 in seed_result
    assert ev.rehearsed(r, "exp2a/state", ["door_1"]) == 0.0
