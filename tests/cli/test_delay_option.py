"""``--delay`` and ``--delay-form`` of ``habsom score`` and ``habsom live``: the scoring path
learns each scan later (``DelayedLearning``), resumable from its state file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import defaults
from habsom.cli import _options as O
from habsom.cli.app import app
from habsom.errors import ParameterError
from habsom.live.runner import StateKeeper
from habsom.models.registry import make_model
from habsom.pipeline import ScoreConfig, build_model, score_log
from habsom.pipeline.delayed import DEFAULT_FORM, FORMS, DelayedLearning, load_model, with_delay
from habsom.state import read_state

runner = CliRunner()
DIM = 8


def _log(path: Path, X: np.ndarray) -> Path:
    head = ",".join(f"input_{i}" for i in range(X.shape[1]))
    np.savetxt(path, X, delimiter=",", header=head, comments="", fmt="%.6f")
    return path


@pytest.fixture(scope="module")
def scans() -> np.ndarray:
    X = np.random.default_rng(3).random((240, DIM))
    X[120:140, 2:4] = 0.97  # something new: its scans wait to be learned
    return X


def _score(tmp_path: Path, log: Path, name: str, *args: str) -> bytes:
    out = tmp_path / f"{name}.csv"
    res = runner.invoke(app, ["score", str(log), "--out", str(out), *args])
    assert res.exit_code == 0, res.output
    return out.read_bytes()


def _body(csv: bytes) -> list[bytes]:
    return csv.splitlines()[1:]


# ------------------------------------------------------------------------ the options


@pytest.mark.parametrize("form", FORMS)
def test_the_options_round_trip_into_the_config_and_the_saved_state(
    tmp_path: Path, scans: np.ndarray, form: str
) -> None:
    config = O.run_config(
        {"delay": 4, "delay_form": O.DelayFormChoice(form), "preset": O.PAPER, "model": None}
    )
    assert (config.delay, config.delay_form) == (4, form)
    log = _log(tmp_path / "log.csv", scans[:60])
    save = tmp_path / "s.npz"
    _score(tmp_path, log, "o", "--delay", "4", "--delay-form", form, "--save", str(save))
    name, meta, _ = read_state(save)
    assert (name, meta["delay"], meta["form"]) == ("delayed", 4, form)
    assert isinstance(load_model(save), DelayedLearning)


def test_no_delay_given_is_none_and_a_delay_alone_takes_the_default_form(
    tmp_path: Path, scans: np.ndarray
) -> None:
    plain = O.run_config({"delay": None, "delay_form": None, "preset": O.PAPER, "model": None})
    assert (plain.delay, plain.delay_form) == (None, None)
    assert "delay" not in defaults.PRESETS["paper"]  # the paper's filter learns at once
    save = tmp_path / "s.npz"
    _score(
        tmp_path, _log(tmp_path / "log.csv", scans[:30]), "o", "--delay", "2", "--save", str(save)
    )
    assert read_state(save)[1]["form"] == DEFAULT_FORM


def test_delay_0_is_no_delay_byte_for_byte(tmp_path: Path, scans: np.ndarray) -> None:
    log = _log(tmp_path / "log.csv", scans)
    for preset in ("paper", "detect"):
        s0, s1 = tmp_path / f"{preset}0.npz", tmp_path / f"{preset}.npz"
        zero = _score(tmp_path, log, "z", "--preset", preset, "--delay", "0", "--save", str(s0))
        plain = _score(tmp_path, log, "p", "--preset", preset, "--save", str(s1))
        assert zero == plain
        assert s0.read_bytes() == s1.read_bytes()
        assert read_state(s1)[0] == defaults.PRESETS[preset]["model"]


def test_a_delay_changes_the_scores_and_learns_later(scans: np.ndarray) -> None:
    from habsom.io.log import ScanLog

    log = ScanLog(values=scans, kind="inputs")
    plain = score_log(log, ScoreConfig(model="gwr", novelty="range"))
    late = score_log(log, ScoreConfig(model="gwr", novelty="range", delay=5))
    assert isinstance(late.model, DelayedLearning) and late.model.delay == 5
    assert late.model.n_learned + late.model.n_pending == len(scans)
    assert not np.array_equal(plain.novelty, late.novelty)
    assert np.array_equal(plain.novelty[:1], late.novelty[:1])  # nothing learned yet


# ------------------------------------------------------------------------ resumable


def _waiting_after(scans: np.ndarray, form: str, start: int) -> int:
    """The first count of scans from ``start`` on after which some wait to be learned."""
    m = build_model(ScoreConfig(model="gwr", novelty="range", delay=5, delay_form=form), DIM)
    assert isinstance(m, DelayedLearning)
    for t, x in enumerate(scans):
        m.step(x)
        if t >= start and m.n_pending:
            return t + 1
    raise AssertionError("no scan waits")


@pytest.mark.parametrize("form", FORMS)
def test_stopped_and_resumed_from_its_state_is_one_run(
    tmp_path: Path, scans: np.ndarray, form: str
) -> None:
    cut = _waiting_after(scans, form, 100)  # stopped while scans wait to be learned
    whole, first, second = (tmp_path / f"{n}.csv" for n in ("whole", "first", "second"))
    _log(whole, scans)
    _log(first, scans[:cut])
    _log(second, scans[cut:])
    opts = ("--preset", "detect", "--delay", "5", "--delay-form", form)
    one = _score(tmp_path, whole, "one", *opts, "--save", str(tmp_path / "one.npz"))
    a = _score(tmp_path, first, "a", *opts, "--save", str(tmp_path / "a.npz"))
    assert read_state(tmp_path / "a.npz")[2]["pending"].shape[0] > 0
    resume = ("--state", str(tmp_path / "a.npz"), "--save", str(tmp_path / "b.npz"))
    b = _score(tmp_path, second, "b", "--preset", "detect", *resume)  # the delay: the state's
    assert _body(one) == _body(a) + _body(b)
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()


@pytest.mark.slow
def test_live_stopped_and_resumed_is_the_one_run_of_score(
    tmp_path: Path, scans: np.ndarray
) -> None:
    cut = _waiting_after(scans, DEFAULT_FORM, 100)
    whole, first, second = (tmp_path / f"{n}.csv" for n in ("whole", "first", "second"))
    _log(whole, scans)
    _log(first, scans[:cut])
    _log(second, scans[cut:])
    saved = tmp_path / "one.npz"
    one = _score(tmp_path, whole, "one", "--preset", "detect", "--delay", "5", "--save", str(saved))
    state, rows = tmp_path / "live.npz", []
    for part, extra in ((first, ("--delay", "5")), (second, ())):
        out = tmp_path / f"live-{part.name}"
        live = ["live", str(part), "--fast", "--out", str(out), "--state", str(state)]
        res = runner.invoke(app, [*live, "--preset", "detect", *extra])
        assert res.exit_code == 0, res.output
        rows += [r.partition(b",")[2] for r in _body(out.read_bytes())]  # its time_s dropped
    assert rows == _body(one)
    assert state.read_bytes() == saved.read_bytes()  # the waiting scans included


def test_a_resumed_run_takes_new_parameters_on_the_wrapped_model(
    tmp_path: Path, scans: np.ndarray
) -> None:
    save = tmp_path / "s.npz"
    DelayedLearning(make_model("gwr", DIM, seed=0), 3).save(save)
    m = build_model(ScoreConfig(state=save, novelty="mismatch"), DIM)
    assert isinstance(m, DelayedLearning) and m.delay == 3
    assert m.model.params.novelty == "mismatch"


def test_the_live_keeper_saves_a_queue_that_changed_while_nothing_was_learned(
    tmp_path: Path, scans: np.ndarray
) -> None:
    d = DelayedLearning(make_model("som", DIM, seed=0, rows=3, cols=3), 10, form="rolling")
    keeper = StateKeeper(tmp_path / "s.npz", every_s=1.0)
    d.step(scans[0])
    assert keeper.save(d)  # type: ignore[arg-type]
    d.step(scans[1])  # queued, nothing learned
    assert d.n_learned == 0 and keeper.save(d)  # type: ignore[arg-type]
    assert DelayedLearning.load(tmp_path / "s.npz").n_pending == 2


# ------------------------------------------------------------------------ refused


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (("--delay", "-1"), "--delay"),
        (("--delay", "two"), "--delay"),
        (("--delay-form", "later"), "--delay-form"),
        (("--delay-form", "hold"), "--delay-form"),  # a form without a delay
    ],
)
def test_bad_values_are_refused_naming_the_option(
    tmp_path: Path, scans: np.ndarray, args: tuple[str, ...], named: str
) -> None:
    log = _log(tmp_path / "log.csv", scans[:20])
    out = tmp_path / "o.csv"
    for command in (["score", str(log), "--out", str(out)], ["live", str(log), "--fast"]):
        res = runner.invoke(app, [*command, *args])
        assert res.exit_code != 0 and named in res.output, res.output
    assert not out.exists()


def test_a_saved_delay_is_kept_and_another_refused(tmp_path: Path, scans: np.ndarray) -> None:
    log = _log(tmp_path / "log.csv", scans[:30])
    save = tmp_path / "s.npz"
    _score(tmp_path, log, "a", "--delay", "5", "--save", str(save))
    same = _score(tmp_path, log, "b", "--state", str(save), "--delay", "5")
    assert same == _score(tmp_path, log, "c", "--state", str(save))
    another_form = next(f for f in FORMS if f != DEFAULT_FORM)
    for other in (("--delay", "3"), ("--delay", "0"), ("--delay-form", another_form)):
        res = runner.invoke(
            app, ["score", str(log), "--out", str(tmp_path / "x.csv"), "--state", str(save), *other]
        )
        assert res.exit_code != 0 and other[0] in res.output and "delay of 5" in res.output


def test_the_library_refuses_bad_delays_naming_them() -> None:
    with pytest.raises(ParameterError, match="delay=-1"):
        ScoreConfig(delay=-1)
    with pytest.raises(ParameterError, match="delay_form='soon'"):
        ScoreConfig(delay_form="soon")
    m = make_model("som", DIM, seed=0, rows=3, cols=3)
    with pytest.raises(ParameterError, match="delay=True"):
        with_delay(m, True, None)
    assert with_delay(m, 0, None) is m and with_delay(m, None, None) is m


@pytest.mark.slow  # draws a picture (matplotlib)
def test_show_map_draws_the_model_a_delayed_state_wraps(tmp_path: Path, scans: np.ndarray) -> None:
    log = _log(tmp_path / "log.csv", scans[:40])
    save, png = tmp_path / "s.npz", tmp_path / "map.png"
    _score(tmp_path, log, "o", "--delay", "3", "--save", str(save))
    res = runner.invoke(app, ["show-map", str(save), "--out", str(png), "--log", str(log)])
    assert res.exit_code == 0, res.output
    assert png.stat().st_size > 1000
