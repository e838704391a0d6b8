"""Every command that writes applies the output policy before any work, and says what it wrote."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom.cli.app import app

runner = CliRunner()


def _log(path: Path, n: int = 30) -> Path:
    rows = np.random.default_rng(0).uniform(0.2, 3.5, size=(n, 16))
    head = ",".join(f"sonar_{j}" for j in range(16))
    path.write_text(head + "\n" + "\n".join(",".join(f"{v:.3f}" for v in r) for r in rows) + "\n")
    return path


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def _refused(args: list[str], folder: Path, match: str) -> None:
    before = _snapshot(folder)
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert match in " ".join(r.output.split()), r.output
    assert "Traceback" not in r.output
    assert _snapshot(folder) == before  # nothing written, nothing changed, nothing left


@pytest.mark.parametrize(
    "extra",
    [
        ["--out", "{in}"],
        ["--out", "o.csv", "--save", "{in}"],
        ["--out", "o.csv", "--plot", "{png}"],
        ["--out", "{link}"],
    ],
)
def test_score_never_writes_over_its_input(tmp_path: Path, extra: list[str]) -> None:
    src = _log(tmp_path / "in.csv")
    (tmp_path / "link.csv").symlink_to(src)
    (tmp_path / "in.png").symlink_to(src)
    names = {"in": src, "link": tmp_path / "link.csv", "png": tmp_path / "in.png"}
    args = [a.format(**names) for a in extra]
    args = [str(tmp_path / a) if a in ("o.csv",) else a for a in args]
    _refused(["score", str(src), *args], tmp_path, "also an input")


def test_readme_example_more_csv_out_more_csv_is_refused(tmp_path: Path) -> None:
    more = _log(tmp_path / "more.csv")
    NoveltyFilter(16, seed=0).save(tmp_path / "filter.npz")
    args = ["score", str(more), "--ranges", "--out", str(more)]
    _refused([*args, "--state", str(tmp_path / "filter.npz"), "--no-learn"], tmp_path, "input")


def test_score_refuses_one_file_as_two_outputs(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    o = str(tmp_path / "o.csv")
    _refused(["score", str(src), "--out", o, "--save", o], tmp_path, "given twice")


def test_score_refuses_out_over_the_state_it_reads(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    NoveltyFilter(16, seed=0).save(tmp_path / "f.npz")
    (tmp_path / "f.png").symlink_to(tmp_path / "f.npz")
    state, plot = str(tmp_path / "f.npz"), str(tmp_path / "f.png")
    _refused(
        ["score", str(src), "--out", str(tmp_path / "o.csv"), "--plot", plot, "--state", state],
        tmp_path,
        "also an input",
    )


def test_score_may_save_the_state_it_started_from(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    state = tmp_path / "f.npz"
    NoveltyFilter(16, seed=0).save(state)
    state.chmod(0o600)
    r = runner.invoke(
        app,
        [
            "score",
            str(src),
            "--out",
            str(tmp_path / "o.csv"),
            "--state",
            str(state),
            "--save",
            str(state),
        ],
    )
    assert r.exit_code == 0, r.output
    assert NoveltyFilter.load(state).n_learned == 30
    assert state.stat().st_mode & 0o777 == 0o600


def test_score_refuses_a_fifo_output_before_reading(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    os.mkfifo(tmp_path / "pipe")
    _refused(
        ["score", str(src), "--out", str(tmp_path / "o.csv"), "--save", str(tmp_path / "pipe")],
        tmp_path,
        "FIFO",
    )


def test_score_plot_without_suffix_reports_the_png_it_wrote(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    r = runner.invoke(
        app, ["score", str(src), "--out", str(tmp_path / "o.csv"), "--plot", str(tmp_path / "e6")]
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "e6.png").read_bytes()[:4] == b"\x89PNG"
    assert f"plot{tmp_path / 'e6.png'}" in "".join(r.output.split())


def test_sim_trial_refuses_to_write_over_its_environment(tmp_path: Path) -> None:
    from importlib import resources

    from habsom.sim.environment import SHIPPED

    env = tmp_path / "env.toml"
    env.write_text(resources.files("habsom.sim.environments").joinpath(SHIPPED["A"]).read_text())
    _refused(["sim", "trial", str(env), "--out", str(env)], tmp_path, "also an input")


def test_sim_show_refuses_to_draw_over_its_trial(tmp_path: Path) -> None:
    trial = tmp_path / "t.csv"
    r = runner.invoke(app, ["sim", "trial", "A", "--out", str(trial), "--length-m", "2"])
    assert r.exit_code == 0, r.output
    (tmp_path / "t.png").symlink_to(trial)
    args = ["sim", "show", "A", "--trial", str(trial), "--out", str(tmp_path / "t.png")]
    _refused(args, tmp_path, "also an input")
    _refused([*args[:-1], str(trial)], tmp_path, "not a picture format")


@pytest.mark.parametrize("cmd", [["curves"], ["sim", "show", "A"]])
def test_figure_commands_report_the_real_path(
    tmp_path: Path, cmd: list[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, [*cmd, "--out", "e6"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "e6.png").read_bytes()[:4] == b"\x89PNG"
    assert "wrote e6.png" in " ".join(r.output.split())
    assert not (tmp_path / "e6").exists()
    _refused([*cmd, "--out", "."], tmp_path, "folder")
    _refused([*cmd, "--out", "x.csv"], tmp_path, "figure")


def test_curves_refuses_a_link_to_a_device(tmp_path: Path) -> None:
    (tmp_path / "null.png").symlink_to(os.devnull)
    _refused(["curves", "--out", str(tmp_path / "null.png")], tmp_path, "device")


def test_uci_refuses_an_output_that_is_its_data(tmp_path: Path) -> None:
    import shutil

    data = Path(__file__).parents[2] / "data" / "uci-wall-following" / "sensor_readings_24.data"
    shutil.copy(data, tmp_path / "table.md")
    _refused(
        ["uci", "--data", str(tmp_path / "table.md"), "--out", str(tmp_path), "--seeds", "1"],
        tmp_path,
        "also an input",
    )


def test_reproduce_refuses_a_read_only_report_before_running(tmp_path: Path) -> None:
    (tmp_path / "REPORT.md").write_text("keep")
    (tmp_path / "REPORT.md").chmod(0o444)
    _refused(["reproduce", "--out", str(tmp_path), "--seeds", "1"], tmp_path, "read-only")
    _refused(["reproduce", "--out", str(tmp_path / "REPORT.md")], tmp_path, "not a folder")


def test_live_replay_refuses_to_write_over_the_log_it_replays(tmp_path: Path) -> None:
    src = _log(tmp_path / "in.csv")
    _refused(["live", str(src), "--fast", "--out", str(src)], tmp_path, "also an input")
    state = tmp_path / "s.npz"
    NoveltyFilter(16, seed=0).save(state)
    args = ["live", str(src), "--fast", "--state", str(state), "--out", str(state)]
    _refused(args, tmp_path, "given twice")


def test_benchmark_refuses_a_read_only_result_before_running(tmp_path: Path) -> None:
    (tmp_path / "benchmark.json").write_text("{}")
    (tmp_path / "benchmark.json").chmod(0o444)
    _refused(["benchmark", "--out", str(tmp_path), "--quick"], tmp_path, "read-only")
