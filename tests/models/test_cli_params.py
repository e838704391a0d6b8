"""``--param NAME=VALUE``: any parameter of the chosen model from the command line, checked
against that model's table; the SOM's own flags keep working."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter, ranges_to_inputs
from habsom.cli.app import app
from habsom.io import read_csv
from habsom.models.gwr import GrowingNoveltyFilter

R = np.random.default_rng(4).uniform(0.2, 5.0, (150, 16))
X = ranges_to_inputs(R)


@pytest.fixture
def log(tmp_path: Path) -> Path:
    path = tmp_path / "in.csv"
    head = ",".join(f"range_{i}" for i in range(16))
    path.write_text(head + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in R) + "\n")
    return path


def _score(log: Path, *args: str) -> tuple[int, str, Path]:
    out = log.with_name("out.csv")
    res = CliRunner().invoke(app, ["score", str(log), "--out", str(out), "--seed", "2", *args])
    return res.exit_code, res.output, out


def test_gwr_parameters_from_the_command_line(log: Path) -> None:
    with pytest.warns(UserWarning, match="is full"):  # the CLI's model fills its 7 slots
        code, output, out = _score(
            log, "--model", "gwr", "--param", "max_nodes=7", "--param", "activity_threshold=0.99",
            "--param", "max_age=5", "--param", "firing_threshold=0.9", "--alpha", "2",
        )  # fmt: skip
    assert code == 0, output
    want = GrowingNoveltyFilter(
        16, seed=2, max_nodes=7, activity_threshold=0.99, max_age=5, alpha=2.0,
        firing_threshold=0.9,
    )  # fmt: skip
    with pytest.warns(UserWarning, match="is full"):
        t = want.trace(X)
    assert read_csv(out).column("novelty").tolist() == t.novelty.tolist()
    assert want.n_nodes == 7


def test_som_flags_and_params_together(log: Path) -> None:
    code, output, out = _score(log, "--eta", "0.5", "--param", "radius=0")
    assert code == 0, output
    want = NoveltyFilter(16, seed=2, eta=0.5, radius=0).trace(X)
    np.testing.assert_allclose(read_csv(out).column("novelty"), want.novelty, rtol=1e-12)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "gwr", "--param", "max_nodes=1"], "max_nodes=1 must lie in [2, 2**24]"),
        (["--model", "gwr", "--eta", "0.1"], "--eta: not a parameter of the 'gwr' model"),
        (["--param", "max_nodes=10"], "unknown parameter 'max_nodes'"),
        (["--param", "rows=3"], "rows is set when the model is made"),
        (["--param", "radius=x"], "radius='x' must be an integer"),
        (["--param", "eta"], "must read NAME=VALUE"),
        (["--param", "radius=0", "--radius", "1"], "radius given twice"),
    ],
)
def test_bad_params_are_refused_naming_them(log: Path, args: list[str], message: str) -> None:
    code, output, out = _score(log, *args)
    assert code == 2 and message in " ".join(output.split()), output
    assert not out.exists()
