"""``habsom live --source replay``: the real bag scores as ``habsom score`` does; SIGKILL and
restart from the state file; the live scorer on bad messages."""

from __future__ import annotations

import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom._atomic import _temp_name
from habsom.cli.app import app
from habsom.core.protocol import NOVELTY_READOUTS
from habsom.errors import TimeWarning
from habsom.io import read_csv
from habsom.io.stream import iter_scans
from habsom.live import LiveScorer
from habsom.live.runner import MAX_PAUSE_S, ReplaySource, StateKeeper, run
from habsom.pipeline import ScoreConfig
from tests.live.helpers import habsom_cmd, laser_scans, odometry, start_live, wait_until

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data/ros-laserscan/scan_tools_demo_big.bag"


def _score(*args: str) -> None:
    res = subprocess.run(habsom_cmd("score", *args), capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_replay_of_the_real_bag_equals_habsom_score(tmp_path: Path) -> None:
    live, ref = tmp_path / "live.csv", tmp_path / "ref.csv"
    res = subprocess.run(
        habsom_cmd("live", str(BAG), "--fast", "--out", str(live)),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert "scored 360 scans" in res.stderr and "roslib/Header" in res.stderr
    _score(str(BAG), "--out", str(ref))
    a, b = read_csv(live), read_csv(ref)
    np.testing.assert_array_equal(a.column("novelty"), b.column("novelty"))
    np.testing.assert_array_equal(a.column("winner"), b.column("winner"))
    np.testing.assert_array_equal(a.column("time_s"), b.column("time_s"))
    assert b.column("novelty").min() < 0.2  # it learned: not a comparison of constants


def test_replay_is_paced_at_the_recorded_rate() -> None:
    clock = [0.0]
    slept: list[float] = []

    def sleep(dt: float) -> None:
        slept.append(dt)
        clock[0] += dt

    src = ReplaySource(iter_scans(BAG), speed=4.0, clock=lambda: clock[0], sleep=sleep)
    scorer = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    stats = run(src, scorer)
    assert stats.results == 360
    # 360 scans at 10 Hz span 35.8 s; at 4x speed the replay takes a quarter of that
    assert clock[0] == pytest.approx(35.8 / 4, rel=0.01)


def test_a_replay_cuts_long_pauses_and_sends_steps_back_at_once(tmp_path: Path) -> None:
    # times 0, 0.1, a wrapped 32-bit counter's jump (2^32 s), then back to 0.3, 0.4
    times = [0.0, 0.1, 2.0**32, 0.3, 0.4]
    log = tmp_path / "wrapped.csv"
    rows = [f"{t!r}," + ",".join(["1.5"] * 16) for t in times]
    log.write_text("time_s," + ",".join(f"range_{i}" for i in range(16)) + "\n" + "\n".join(rows))
    clock = [0.0]
    released: list[float] = []

    def sleep(dt: float) -> None:
        clock[0] += dt

    with pytest.warns(TimeWarning, match="wrapped time"):  # the log's broken clock is said
        src = ReplaySource(iter_scans(log), speed=1.0, clock=lambda: clock[0], sleep=sleep)
        while not src.exhausted:
            if src.receive(0.5):
                released.append(clock[0])
    assert len(released) == 5
    steps = np.diff(released)
    # the pause is cut to MAX_PAUSE_S, the step back goes at once, the rest at the log's pace
    np.testing.assert_allclose(steps, [0.1, MAX_PAUSE_S, 0.0, 0.1], atol=1e-9)


def test_sigkill_then_restart_goes_on_from_the_last_save(tmp_path: Path) -> None:
    state = tmp_path / "filter.npz"
    proc = start_live(str(BAG), "--speed", "4", "--state", str(state), "--save-every", "0.5")
    try:
        assert wait_until(state.exists, 30.0), "no state saved"
        time.sleep(1.2)  # a few more saves, mid-run (the replay takes 9 s)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    saved = NoveltyFilter.load(state)  # the file is whole
    assert 0 < saved.n_learned < 360
    # A kill that lands mid-save (likelier the slower the disk's fsync) leaves that save's
    # temporary file, named by the killed run's pid; the target itself is never half-written,
    # and the next write into the folder removes the dead run's temporaries.
    stale = rf"\.filter\.npz\.{proc.pid}-[0-9a-f]{{8}}-[0-9a-f]{{8}}\.habsom-tmp\.npz"
    left = [p.name for p in tmp_path.iterdir() if p.name != "filter.npz"]
    assert all(re.fullmatch(stale, n) for n in left), left
    _temp_name(state, pid=proc.pid).write_bytes(b"half")
    kept = tmp_path / "kept.npz"
    shutil.copy(state, kept)
    # the restarted run starts from the last save: the same numbers as scoring from it
    out, ref = tmp_path / "again.csv", tmp_path / "ref.csv"
    res = subprocess.run(
        habsom_cmd("live", str(BAG), "--fast", "--state", str(state), "--out", str(out)),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert not [p.name for p in tmp_path.iterdir() if "habsom-tmp" in p.name]
    _score(str(BAG), "--out", str(ref), "--state", str(kept), "--save", str(tmp_path / "s.npz"))
    np.testing.assert_array_equal(read_csv(out).column("novelty"), read_csv(ref).column("novelty"))
    assert NoveltyFilter.load(state).n_learned == saved.n_learned + 360
    np.testing.assert_array_equal(
        NoveltyFilter.load(state).weights, NoveltyFilter.load(tmp_path / "s.npz").weights
    )


def test_state_keeper_saves_once_a_period() -> None:
    now = [0.0]
    saved: list[int] = []

    class Model:
        n_learned = 0

        def save(self, path: object) -> None:
            saved.append(self.n_learned)

    keeper = StateKeeper(Path("unused.npz"), every_s=10.0, clock=lambda: now[0])
    m = Model()
    for t in range(35):
        now[0] = float(t)
        m.n_learned = t
        keeper.maybe_save(m)  # type: ignore[arg-type]
    assert saved == [10, 20, 30]
    with pytest.raises(ValueError, match="every_s"):
        StateKeeper(None, every_s=0)


def test_live_scorer_skips_bad_messages_and_counts_them() -> None:
    scans = laser_scans(6)
    clean = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    want = [r.novelty for m in scans if (r := clean.feed(m)) is not None]
    scorer = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    short = laser_scans(1, beams=8)[0]  # fewer beams than sectors
    bad = [short, odometry(0), "not a message", scans[0].header]
    got = []
    for i, m in enumerate(scans):
        got.append(scorer.feed(m))
        scorer.feed(bad[i % len(bad)])
    assert [g.novelty for g in got if g is not None] == want
    c = scorer.counts
    assert c.scored == 6 and c.n_rejected == 4  # odometry is not a rejection
    assert any("8 beams" in r for r in c.rejected)


def test_live_scorer_restarts_when_the_clock_goes_back() -> None:
    scans = laser_scans(4)
    scorer = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    for m in scans:
        scorer.feed(m)
    assert scorer.feed(scans[2]) is not None  # 25 ms back is jitter, not a restart
    assert scorer.counts.restarts == 0
    late = laser_scans(1)[0]
    late.header.stamp.sec -= 10
    assert scorer.feed(late) is not None
    assert scorer.counts.restarts == 1


def test_range_rings_from_messages() -> None:
    from tests.live.helpers import T, header

    scorer = LiveScorer(lambda dim: NoveltyFilter(dim, seed=0), ScoreConfig())
    results = []
    for i in range(5):
        for j in range(4):
            msg = T["sensor_msgs/msg/Range"](
                header=header(10**9 + i * 10**8 + j, f"sonar_{j}"),
                radiation_type=0,
                field_of_view=0.4,
                min_range=0.05,
                max_range=5.0,
                range=1.0 + j,
                variance=0.0,
            )
            r = scorer.feed(msg, topic="/sonar")
            if r is not None:
                results.append(r)
    assert len(results) == 5 and scorer.model is not None and scorer.model.dim == 4
    assert results[0].inputs.tolist() == [0.75, 0.5, 0.25, 0.0]


class _BusyTransport:
    """A transport whose queue overflowed: it hands over what it kept and counts the rest."""

    def __init__(self, messages: list[object]) -> None:
        self.waiting = list(messages)
        self.subscribed: list[tuple[str, str]] = []
        self.closed = False

    def subscribe(self, topic: str, msgtype: str) -> None:
        self.subscribed.append((topic, msgtype))

    def receive(self, timeout: float) -> list[object]:
        out, self.waiting = self.waiting[:10], self.waiting[10:]
        return out

    @property
    def dropped(self) -> int:
        return 17

    def close(self) -> None:
        self.closed = True


def test_transport_source_reports_drops_and_scores_what_arrived() -> None:
    from habsom.live.runner import TransportSource
    from habsom.transports import Message

    scans = laser_scans(25)
    bus = _BusyTransport(
        [Message("/scan", "sensor_msgs/msg/LaserScan", time.monotonic_ns(), m) for m in scans]
    )
    src = TransportSource(bus, scan_topics=["/scan"], odom_topic="/odom")  # type: ignore[arg-type]
    assert bus.subscribed == [
        ("/scan", "sensor_msgs/msg/LaserScan"),
        ("/odom", "nav_msgs/msg/Odometry"),
    ]
    scorer = LiveScorer(NoveltyFilter(16, seed=0), ScoreConfig())
    stats = run(src, scorer, max_results=25)
    assert stats.results == 25 and src.dropped == 17
    assert len(stats.latency_ns) == 25 and stats.latency_ms()["median"] >= 0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "needs a LOG"),
        ([str(BAG), "--source", "dds"], "takes no LOG"),
        ([str(BAG), "--out", "x.txt"], ".csv"),
        ([str(BAG), "--speed", "0"], "--speed"),
    ],
)
def test_live_refuses_bad_options_in_one_line(args: list[str], message: str) -> None:
    res = CliRunner().invoke(app, ["live", *args])
    assert res.exit_code == 2, res.stderr
    assert res.stderr.startswith("error:") and message in res.stderr
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr  # one line


@pytest.mark.parametrize(
    ("option", "bad", "choices"),
    [
        ("--source", "carrier-pigeon", "'replay', 'dds', 'zenoh'"),
        ("--scan-type", "sonar", "'laser', 'range'"),
        ("--zenoh-mode", "router", "'peer', 'client'"),
        ("--time-base", "fortnight", "'presentation', 'second', 'metre'"),
        ("--distro", "rolling", "'humble', 'iron', 'jazzy', 'kilted'"),
        ("--model", "kmeans", "'som', 'gwr'"),
        ("--novelty", "surprise", ", ".join(repr(r) for r in NOVELTY_READOUTS)),
    ],
)
def test_live_options_of_a_closed_set_name_the_choices(option: str, bad: str, choices: str) -> None:
    res = CliRunner().invoke(app, ["live", str(BAG), option, bad])
    assert res.exit_code == 2
    last = res.output.strip().splitlines()[-1]
    assert last.startswith(f"Error: Invalid value for '{option}'"), res.output
    assert last.endswith(f"{bad!r} is not one of {choices}."), res.output
    shown = "<" + choices.replace("'", "").replace(", ", "|") + ">"
    help_text = CliRunner().invoke(app, ["live", "--help"], terminal_width=200).output
    assert f"{option} {shown}" in " ".join(help_text.split())


def test_a_state_of_another_size_stops_the_run_with_one_line(tmp_path: Path) -> None:
    state = tmp_path / "small.npz"
    NoveltyFilter(4, seed=0).save(state)  # 4: a length the other tests compile too
    before = state.read_bytes()
    res = subprocess.run(
        habsom_cmd("live", str(BAG), "--fast", "--state", str(state)),
        capture_output=True,
        text=True,
        timeout=60,
    )
    last = res.stderr.strip().splitlines()[-1]
    assert res.returncode == 2 and last.startswith("error:"), res.stderr
    assert "16 inputs" in last and "expects 4" in last and "Traceback" not in res.stderr
    assert state.read_bytes() == before  # the saved model is untouched


def test_a_run_says_whether_it_resumes_a_state_or_starts_fresh(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    rows = [
        ",".join(f"{v:.3f}" for v in r) for r in np.random.default_rng(0).uniform(0.3, 3, (30, 16))
    ]
    log.write_text(",".join(f"range_{i}" for i in range(16)) + "\n" + "\n".join(rows) + "\n")
    state = tmp_path / "s.npz"
    runner = CliRunner()
    argv = ["live", str(log), "--fast", "--out", str(tmp_path / "o.csv"), "--state", str(state)]
    first = runner.invoke(app, argv)
    assert first.exit_code == 0, first.output
    assert f"a fresh som model (its state will be saved to {state})" in " ".join(
        first.output.split()
    )
    again = runner.invoke(app, argv)
    assert again.exit_code == 0, again.output
    learned = NoveltyFilter.load(state).n_learned - 30  # before this run's 30 scans
    assert f"resuming som from {state}: {learned} scans learned" in " ".join(again.output.split())
