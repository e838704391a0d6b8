"""``--preset``: a named model and readout, which --model and --novelty override."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from habsom import defaults
from habsom.cli.app import app

BAG = Path(__file__).resolve().parents[2] / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
runner = CliRunner()


def _score(tmp_path: Path, name: str, *args: str) -> bytes:
    out = tmp_path / f"{name}.csv"
    res = runner.invoke(app, ["score", str(BAG), "--out", str(out), *args])
    assert res.exit_code == 0, res.output
    return out.read_bytes()


def test_detect_is_its_model_and_readout_and_paper_the_default(tmp_path: Path) -> None:
    detect = defaults.PRESETS["detect"]
    assert defaults.PRESET == "paper" and detect != defaults.PRESETS["paper"]
    spelled = _score(
        tmp_path, "spelled", "--model", detect["model"], "--novelty", detect["novelty"]
    )
    assert _score(tmp_path, "detect", "--preset", "detect") == spelled
    plain = _score(tmp_path, "plain")
    assert _score(tmp_path, "paper", "--preset", "paper") == plain
    assert plain != spelled


def test_model_and_novelty_override_the_preset(tmp_path: Path) -> None:
    mine = _score(tmp_path, "mine", "--preset", "detect", "--novelty", "mismatch")
    assert mine == _score(tmp_path, "spelled", "--model", "gwr", "--novelty", "mismatch")
    som = _score(tmp_path, "som", "--preset", "detect", "--model", "som")
    assert som == _score(tmp_path, "som-range", "--model", "som", "--novelty", "range")


def test_an_unknown_preset_names_the_choices() -> None:
    res = runner.invoke(app, ["score", str(BAG), "--out", "x.csv", "--preset", "best"])
    assert res.exit_code == 2
    assert "paper" in res.output and "detect" in res.output
