"""Scoring with any model and readout: --model, --novelty, and the winner's distance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter, ranges_to_inputs
from habsom.cli.app import app
from habsom.core.protocol import NoveltyReadout
from habsom.io import ScanLog, read_csv
from habsom.models.registry import MODELS, make_model
from habsom.pipeline import ScoreConfig, score_log
from habsom.state import load_state

R = np.random.default_rng(3).uniform(0.2, 5.0, (300, 16))
X = ranges_to_inputs(R)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("novelty", ["efficacy", "mismatch", "combined"])
def test_score_log_is_the_models_trace(model: str, novelty: NoveltyReadout) -> None:
    result = score_log(ScanLog(R, "ranges"), ScoreConfig(model=model, novelty=novelty, seed=2))
    want = make_model(model, 16, seed=2, novelty=novelty).trace(X)
    assert result.model.name == model
    np.testing.assert_array_equal(result.novelty, want.novelty)
    np.testing.assert_array_equal(result.winners, want.winners)
    assert result.winner_distance is not None
    np.testing.assert_array_equal(result.winner_distance, want.distance)


def test_a_saved_model_keeps_its_kind_and_takes_a_new_readout(tmp_path: Path) -> None:
    state = tmp_path / "g.npz"
    make_model("gwr", 16, seed=0).save(state)
    result = score_log(ScanLog(R, "ranges"), ScoreConfig(state=state, novelty="mismatch"))
    assert result.model.name == "gwr"
    g = load_state(state).with_params(novelty="mismatch")
    np.testing.assert_array_equal(result.novelty, g.process(X))
    with pytest.raises(ValueError, match="'gwr' model has no map size"):
        score_log(ScanLog(R, "ranges"), ScoreConfig(model="gwr", rows=4))
    with pytest.raises(ValueError, match="novelty='loud'"):
        ScoreConfig(novelty="loud")


def test_cli_model_novelty_and_the_distance_column(tmp_path: Path) -> None:
    log = tmp_path / "in.csv"
    cols = ",".join(f"range_{i}" for i in range(16))
    log.write_text(cols + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in R) + "\n")
    out = tmp_path / "out.csv"
    args = ["score", str(log), "--out", str(out), "--novelty", "combined", "--seed", "5"]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    t = read_csv(out)
    assert t.names == ["novelty", "novel", "winner", "winner_distance", "efficacy"]
    want = NoveltyFilter(16, seed=5, novelty="combined").trace(X)
    np.testing.assert_allclose(t.column("novelty"), want.novelty, rtol=1e-12)
    np.testing.assert_array_equal(t.column("novel"), want.novelty >= 0.5)
    np.testing.assert_allclose(t.column("winner_distance"), want.distance, rtol=1e-12)
    np.testing.assert_allclose(t.column("efficacy"), want.efficacy, rtol=1e-12)
    res = CliRunner().invoke(app, [*args[:4], "--model", "gwr", "--save", str(tmp_path / "g.npz")])
    assert res.exit_code == 0, res.output
    assert load_state(tmp_path / "g.npz").name == "gwr"
    res = CliRunner().invoke(app, [*args[:4], "--model", "hopfield"])
    assert res.exit_code != 0 and "hopfield" in res.output
