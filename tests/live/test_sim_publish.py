"""``habsom sim publish`` (the simulator's robot on ROS 2 topics) and ``habsom live`` as a pair
on loopback, each in its own process: live's novelty is ``habsom score``'s on the trial the
publisher wrote (``--out``), value for value, over DDS and over Zenoh.

The links are those of the ``replay``/``live`` round trip (``tests.live.helpers.loopback_links``):
DDS bound to ``lo`` on a domain of its own, Zenoh listening on a free ``tcp/127.0.0.1`` port.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from habsom.io import read_csv
from habsom.pipeline import ScoreConfig, score_log
from habsom.sim import read_trial_csv, run_trial
from tests.live.helpers import habsom_cmd, loopback_links, run_pair

N = 30  # scans of a 3 m trial, one every 0.1 m: 15 s at the robot's 0.2 m/s, 1.5 s at --speed 10


@pytest.mark.slow  # two processes started, each compiles: tens of seconds on a busy machine
@pytest.mark.parametrize("kind", ["dds", "zenoh"])
def test_sim_publish_to_live_gives_the_novelty_of_score(tmp_path: Path, kind: str) -> None:
    to, source = loopback_links(kind)
    sent, out = tmp_path / "sent.csv", tmp_path / "live.csv"
    trial = ["A", "--seed", "1", "--length-m", "3", "--speed", "10", "--out", str(sent)]
    live, robot_rc, robot_err = run_pair(
        habsom_cmd("sim", "publish", *trial, *to, "--wait-s", "120"),
        habsom_cmd(
            "live",
            *source,
            "--scan-type",
            "range",
            "--out",
            str(out),
            "--max-results",
            str(N),
            "--duration-s",
            "120",
        ),
        live_timeout=180,
        robot_timeout=120,
    )
    assert live.returncode == 0, live.stderr
    assert robot_rc == 0, robot_err
    assert f"published {N} scans and {N} odometry messages on /scan over {kind}" in robot_err
    assert "no subscriber" not in robot_err  # it waited for live, and live heard every ring
    assert f"scored {N} scans from {16 * N} messages" in live.stderr  # 16 Ranges a ring
    want = score_log(sent, ScoreConfig())
    got = read_csv(out)
    np.testing.assert_array_equal(got.column("novelty"), want.novelty)
    np.testing.assert_array_equal(got.column("winner").astype(int), want.winners)
    steps = np.diff(got.column("time_s"))  # stamped at the robot's pace: 0.1 m at 0.2 m/s
    np.testing.assert_allclose(steps, 0.5, atol=1e-6)


def test_the_trial_written_is_the_trial_sent(tmp_path: Path) -> None:
    """``--out`` is ``sim trial``'s CSV of the same trial, its readings as the float32 they
    travel as; the stream published holds those readings, stamped 0.5 s apart from 0."""
    from habsom.cli.sim import _as_sent, _trial_stream

    t = _as_sent(run_trial("A", 2, length_m=1.0))
    ref = run_trial("A", 2, length_m=1.0)
    np.testing.assert_array_equal(t.ranges, ref.ranges.astype(np.float32))
    assert not np.array_equal(t.ranges, ref.ranges)  # the rounding is real
    scans = list(_trial_stream(t))
    assert [s.stamp_ns for s in scans] == [i * 500_000_000 for i in range(len(t))]
    np.testing.assert_array_equal(np.vstack([s.values for s in scans]), t.ranges)
    assert [s.xy for s in scans] == list(zip(t.x_m.tolist(), t.y_m.tolist(), strict=True))


def test_bad_pacing_is_refused_before_the_trial_runs(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from habsom.cli.app import app

    out = tmp_path / "sent.csv"
    args = ["sim", "publish", "A", "--to", "dds", "--speed", "0", "--out", str(out)]
    r = CliRunner().invoke(app, args)
    assert r.exit_code != 0
    assert "error: --speed 0.0: a positive factor" in r.output, r.output
    assert not out.exists()  # refused before the trial ran or anything was written


def test_the_csv_reads_back_as_a_trial(tmp_path: Path) -> None:
    from habsom.cli.sim import _as_sent
    from habsom.sim import write_trial_csv

    t = _as_sent(run_trial("A", 3, length_m=0.5))
    write_trial_csv(t, tmp_path / "t.csv")
    back = read_trial_csv(tmp_path / "t.csv")
    np.testing.assert_array_equal(back.ranges, t.ranges)  # float32 values survive the text
    assert back.env_name == "A"
