"""Hostile numbers for a run's float options (NaN, infinite, negative, zero): each refused by
its table (:data:`~habsom.pipeline.config.PRESENT_PARAMS`,
:data:`~habsom.pipeline.config.WRITE_PARAMS`) with one line naming the flag, exit status 2,
before anything is read or written."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.errors import ParameterError
from habsom.pipeline import ScoreConfig

runner = CliRunner()

#: Flag -> (the option's name, the values it refuses, what it must be).
REFUSED = {
    "--threshold": ("threshold", ["nan", "-1", "1e309", "-inf"], "at least 0"),
    "--max-range-m": ("max_range", ["nan", "0", "-4", "1e309"], "above 0"),
    "--every-m": ("every_m", ["nan", "0", "-0.1", "inf"], "above 0"),
    "--rate-hz": ("rate", ["nan", "0", "-9", "1e309"], "above 0"),
    "--tau-winner": ("tau_winner", ["nan", "0", "-3", "1e309"], "above 0"),
    "--tau-neighbour": ("tau_neighbour", ["nan", "-1", "inf"], "above 0"),
    "--tau-recover": ("tau_recover", ["nan", "0", "1e309"], "above 0"),
}
CASES = [(flag, v) for flag, (_, values, _) in REFUSED.items() for v in values]


@pytest.fixture
def log(tmp_path: Path) -> Path:
    p = tmp_path / "log.csv"
    p.write_text("time_s,range_0,range_1\n0.0,1.0,2.0\n0.1,1.5,2.5\n0.2,1.0,2.0\n")
    return p


@pytest.mark.parametrize(("flag", "value"), CASES)
def test_score_refuses_a_bad_float_option_in_one_line(
    log: Path, tmp_path: Path, flag: str, value: str
) -> None:
    out = tmp_path / "o.csv"
    out.write_bytes(b"old output\n")
    r = runner.invoke(app, ["score", str(log), "--out", str(out), flag, value])
    assert r.exit_code == 2, r.output
    text = " ".join(r.output.split())
    assert text.startswith(f"error: {flag} ") and REFUSED[flag][2] in text, r.output
    assert "Traceback" not in r.output and len(r.output.strip().splitlines()) == 1
    assert out.read_bytes() == b"old output\n"


def test_live_refuses_a_bad_threshold_too(log: Path, tmp_path: Path) -> None:
    r = runner.invoke(app, ["live", str(log), "--fast", "--out", str(tmp_path / "o.csv"),
                            "--threshold", "nan"])  # fmt: skip
    assert r.exit_code == 2 and "--threshold nan must be a number at least 0" in r.output
    assert not (tmp_path / "o.csv").exists()


def _one(name: str, value: float) -> dict[str, Any]:
    return {name: value}


@given(
    name=st.sampled_from(sorted(v[0] for v in REFUSED.values())),
    value=st.floats(allow_nan=True, allow_infinity=True),
)
def test_a_float_option_is_accepted_exactly_when_finite_and_in_range(
    name: str, value: float
) -> None:
    low_ok = value >= 0 if name == "threshold" else value > 0
    if math.isfinite(value) and low_ok:
        assert getattr(ScoreConfig(**_one(name, value)), name) == value
    else:
        with pytest.raises(ParameterError, match=name):
            ScoreConfig(**_one(name, value))


def test_optional_options_may_be_left_out() -> None:
    c = ScoreConfig()
    assert c.every_m is None and c.rate is None and c.tau_winner is None
    with pytest.raises(ParameterError, match="max_range=None"):
        ScoreConfig(max_range=None)
