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
        tmp_path,
        "spelled",
        *("--model", str(detect["model"]), "--novelty", str(detect["novelty"])),
        *("--threshold", str(detect["threshold"])),
    )
    assert _score(tmp_path, "detect", "--preset", "detect") == spelled
    plain = _score(tmp_path, "plain")
    assert _score(tmp_path, "paper", "--preset", "paper") == plain
    assert plain != spelled


def test_model_and_novelty_override_the_preset(tmp_path: Path) -> None:
    t = str(defaults.PRESETS["detect"]["threshold"])
    mine = _score(tmp_path, "mine", "--preset", "detect", "--novelty", "mismatch")
    spelled = ("--model", "gwr", "--novelty", "mismatch", "--threshold", t)
    assert mine == _score(tmp_path, "spelled", *spelled)
    som = _score(tmp_path, "som", "--preset", "detect", "--model", "som")
    assert som == _score(
        tmp_path, "som-range", "--model", "som", "--novelty", "range", "--threshold", t
    )


def test_an_unknown_preset_names_the_choices() -> None:
    res = runner.invoke(app, ["score", str(BAG), "--out", "x.csv", "--preset", "best"])
    assert res.exit_code == 2
    assert "paper" in res.output and "detect" in res.output


def test_the_preset_sets_the_threshold_unless_one_is_given(tmp_path: Path) -> None:
    rows = _score(tmp_path, "detect", "--preset", "detect").decode().splitlines()
    head = rows[0].split(",")
    novelty = [float(r.split(",")[head.index("novelty")]) for r in rows[1:]]
    novel = [int(r.split(",")[head.index("novel")]) for r in rows[1:]]
    t = float(defaults.PRESETS["detect"]["threshold"])
    assert novel == [int(v >= t) for v in novelty] and 0 < sum(novel) < len(novel)
    given = _score(tmp_path, "given", "--preset", "detect", "--threshold", "0.5").decode()
    flags = [int(r.split(",")[head.index("novel")]) for r in given.splitlines()[1:]]
    assert flags == [int(v >= 0.5) for v in novelty] and sum(flags) > sum(novel)
