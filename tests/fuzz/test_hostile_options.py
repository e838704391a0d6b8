"""Hostile numbers for every command's options (NaN, infinite, negative, zero, too large):
each refused by the parameter table of the record or function that owns it
(:data:`~habsom.pipeline.config.PRESENT_PARAMS`, :data:`~habsom.pipeline.config.WRITE_PARAMS`,
:data:`~habsom.live.app.LIVE_PARAMS`, :data:`~habsom.sim.trial.TRIAL_PARAMS`, the habituation's
table, ...) with one line naming the flag, exit status 2, before anything is read or
written."""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.core.habituation import curve
from habsom.errors import ParameterError
from habsom.live.app import LiveOptions
from habsom.models.som import FilterParams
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
#: Three scans of 16 ranges (the input length the other tests compile).
LOG = (
    "\n".join(
        ["time_s," + ",".join(f"range_{j}" for j in range(16))]
        + [
            f"{0.1 * i:.1f}," + ",".join([f"{1.0 + 0.5 * (i % 2)}", f"{2.0 + 0.5 * (i % 2)}"] * 8)
            for i in range(3)
        ]
    )
    + "\n"
)
CASES = [(flag, v) for flag, (_, values, _) in REFUSED.items() for v in values]


@pytest.fixture
def log(tmp_path: Path) -> Path:
    p = tmp_path / "log.csv"
    p.write_text(LOG)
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


# ------------------------------------------------------------- every command x option x value
#: A command's arguments, given the log, a score output (MCAP) and a folder for its outputs.
Argv = Callable[[Path, Path, Path], list[str]]

COMMANDS: dict[str, Argv] = {
    "score": lambda log, _mcap, d: ["score", str(log), "--out", str(d / "o.csv")],
    "fleet": lambda log, _mcap, d: ["score", str(log), str(log), "--out", str(d / "fleet")],
    "live": lambda log, _mcap, d: ["live", str(log), "--fast", "--out", str(d / "o.csv")],
    "live-paced": lambda log, _mcap, d: ["live", str(log), "--out", str(d / "o.csv")],
    "view": lambda _log, mcap, _d: ["view", str(mcap), "--port", "0"],
    "curves": lambda _log, _mcap, d: ["curves", "--out", str(d / "c.png")],
    "sim trial": lambda _log, _mcap, d: ["sim", "trial", "A", "--out", str(d / "t.csv")],
    "sim show": lambda _log, _mcap, d: ["sim", "show", "A", "--out", str(d / "s.png")],
    "uci": lambda _log, _mcap, d: ["uci", "--out", str(d / "u"), "--seeds", "1"],
    "benchmark": lambda _log, _mcap, d: ["benchmark", "--out", str(d / "b"), "--quick"],
    "reproduce": lambda _log, _mcap, d: ["reproduce", "--out", str(d / "r")],
}
HUGE = "99999999999999999999"
#: (command, flag, values refused, what the message says the flag must be).
OPTIONS: list[tuple[str, str, list[str], str]] = [
    ("score", "--seed", ["-1"], "at least 0"),
    ("fleet", "--workers", [HUGE, "1025"], "in [1, 1024]"),
    ("live", "--speed", ["nan", "inf", "-1", "0", "1e309"], "above 0"),
    ("live-paced", "--speed", ["inf", "nan", "-inf"], "above 0"),
    ("live", "--duration-s", ["nan", "-5", "0", "inf", "1e309"], "above 0"),
    ("live", "--save-every", ["nan", "inf", "0"], "above 0"),
    ("live", "--seed", ["-1"], "at least 0"),
    ("live", "--threshold", ["nan", "-1"], "at least 0"),
    ("view", "--threshold", ["nan", "-1", "1e309", "-inf"], "at least 0"),
    ("view", "--max-range-m", ["nan", "0", "inf"], "above 0"),
    ("curves", "--y0", ["nan", "inf", "-inf", "-1", "0", "1e309"], "above 0"),
    ("curves", "--y0", ["1e300", "1e151"], "at most 1e+150"),
    ("curves", "--alpha", ["nan", "inf", "-1", "0"], "above 0"),
    ("curves", "--tau", ["nan", "1e309", "0", "-1"], "--tau"),
    ("sim trial", "--seed", ["-1"], "at least 0"),
    ("sim trial", "--length-m", ["nan", "inf", "0", "-1", "1e300"], "in (0, 10000]"),
    ("sim trial", "--every-m", ["nan", "0", "-1", "1e300"], "in (0, 10000]"),
    ("sim trial", "--every-m", ["20"], "longer than --length-m 10"),
    ("sim trial", "--noise-m", ["nan", "inf", "-1"], "at least 0"),
    ("sim show", "--seed", ["-1"], "at least 0"),
    ("uci", "--max-range-m", ["nan", "inf", "0", "-1"], "above 0"),
    ("uci", "--tau-recover", ["nan", "inf", "0", "-1"], "above 0"),
    ("uci", "--seeds", [HUGE], "in [1, 10000]"),
    ("benchmark", "--budget", ["nan", "inf", "-inf", "0", "-1", "1e309"], "above 0"),
    ("benchmark", "--seeds", [HUGE], "in [1, 10000]"),
    ("reproduce", "--seeds", [HUGE], "in [1, 10000]"),
]
TABLE = [
    pytest.param(cmd, flag, v, must, id=f"{cmd}{flag}={v}")
    for cmd, flag, values, must in OPTIONS
    for v in values
]


@pytest.fixture(scope="module")
def score_output(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A ``habsom score`` MCAP of a three-scan log (what ``habsom view`` shows)."""
    d = tmp_path_factory.mktemp("view")
    log = d / "log.csv"
    log.write_text(LOG)
    r = runner.invoke(app, ["score", str(log), "--out", str(d / "o.mcap")])
    assert r.exit_code == 0, r.output
    return d / "o.mcap"


@pytest.fixture
def never_serve(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """A view that a regression lets through stops at once instead of serving forever."""
    import habsom.live.runner

    stop = threading.Event()
    stop.set()
    monkeypatch.setattr(habsom.live.runner, "stop_on_signals", lambda: stop)
    yield


@pytest.mark.parametrize(("command", "flag", "value", "must"), TABLE)
def test_every_command_refuses_a_bad_number_in_one_line_naming_its_flag(
    log: Path,
    score_output: Path,
    tmp_path: Path,
    never_serve: None,
    command: str,
    flag: str,
    value: str,
    must: str,
) -> None:
    work = tmp_path / "work"
    work.mkdir()
    (work / "o.csv").write_bytes(b"old output\n")  # where score and live write
    r = runner.invoke(app, [*COMMANDS[command](log, score_output, work), flag, value])
    assert r.exit_code == 2, r.output
    text = " ".join(r.output.split())
    assert text.startswith(f"error: {flag} ") and must in text, r.output
    assert "Traceback" not in r.output and len(r.output.strip().splitlines()) == 1, r.output
    assert [p.name for p in work.iterdir()] == ["o.csv"]  # nothing else written, no folder
    assert (work / "o.csv").read_bytes() == b"old output\n"


def test_an_option_left_at_its_default_or_at_a_bound_is_accepted(tmp_path: Path) -> None:
    """The refusals above are the table's, not of every value: the bounds themselves pass."""
    out = tmp_path / "t.csv"
    r = runner.invoke(app, ["sim", "trial", "A", "--out", str(out), "--length-m", "0.5",
                            "--every-m", "0.5", "--noise-m", "0", "--seed", "0"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert len(out.read_text().splitlines()) == 2  # the header and one scan


@given(
    name=st.sampled_from(["speed", "save_every", "duration_s"]),
    value=st.floats(allow_nan=True, allow_infinity=True),
)
def test_a_live_number_is_accepted_exactly_when_finite_and_positive(
    name: str, value: float
) -> None:
    if math.isfinite(value) and value > 0:
        assert getattr(LiveOptions(**_one(name, value)), name) == value
    else:
        with pytest.raises(ParameterError, match=name):
            LiveOptions(**_one(name, value))


@settings(deadline=None)  # the first example loads (or compiles) the compiled curve
@given(
    y0=st.floats(allow_nan=True, allow_infinity=True),
    alpha=st.floats(0.01, 3.0),
)
def test_curves_accept_exactly_what_a_model_accepts(y0: float, alpha: float) -> None:
    """``habsom curves`` draws :func:`~habsom.core.habituation.curve`, which checks its
    constants by the models' own rules: it refuses exactly what the SOM's parameters do."""
    try:
        FilterParams(alpha=alpha, y0=y0, tau_winner=3.33, tau_neighbour=14.33)
    except ParameterError as exc:
        with pytest.raises(ParameterError) as got:
            curve([1.0, 0.0], tau=3.33, alpha=alpha, y0=y0)
        assert str(got.value) == str(exc)
    else:
        assert curve([1.0, 0.0], tau=3.33, alpha=alpha, y0=y0)[0] == y0
