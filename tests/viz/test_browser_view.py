"""`habsom live ... --view` in Debian's Chromium (Playwright): a replay of the repository's bag
updates the page's novelty trace and heat map as it runs, with the stream's own values,
and draws the scan at its measured bearings over its field of view."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from habsom.cli.app import app
from habsom.io import read_csv
from habsom.state import load_state
from tests.viz.chromium import launched
from tests.viz.servers import listening, start

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data" / "ros-laserscan" / "scan_tools_demo_big.bag"
HABSOM = Path(sys.executable).parent / "habsom"
PNG = b"\x89PNG\r\n\x1a\n"

_STATE = """() => ({
  n: window.habsom.frames.length,
  ended: window.habsom.ended,
  x: document.getElementById('novelty').data[0].x,
  y: document.getElementById('novelty').data[0].y,
  z: document.getElementById('map').data ? document.getElementById('map').data[0].z : null,
  now: document.getElementById('novelty').data[2].y[0],
})"""


_SCAN = """() => ({
  title: document.getElementById('scan').layout.title.text,
  wedge: document.getElementById('scan').data[1].theta,
})"""

VIEW_AT = r"view at (http://127\.0\.0\.1:\d+/)"


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One Chromium for the module's tests; each opens its own pages."""
    yield from launched()


def _start(tmp: Path, *extra: str) -> tuple[subprocess.Popen[str], str]:
    return start(
        [str(HABSOM), "live", str(BAG), "--view", "--view-port", "0", *extra], VIEW_AT, tmp
    )


def test_replay_updates_the_page_with_the_stream_s_values(tmp_path: Path, browser: Any) -> None:
    table, state = tmp_path / "v.csv", tmp_path / "s.npz"
    # at the log's own rate (36 s): a loaded machine's browser still sees the run as it goes
    proc, url = _start(tmp_path, "--speed", "1", "--out", str(table), "--state", str(state))
    snaps: list[dict[str, Any]] = []
    try:
        assert listening(int(url.rsplit(":", 1)[1].strip("/"))) == {"127.0.0.1"}
        page = browser.new_page(viewport={"width": 1300, "height": 820})
        page.goto(url)
        page.wait_for_function("window.habsom.frames.length > 0", timeout=60_000)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            snap = page.evaluate(_STATE)
            if snap["ended"]:
                break
            snaps.append(snap)
            time.sleep(0.7)
        page.wait_for_function("window.habsom.ended", timeout=60_000)
        final = page.evaluate(_STATE)
        frames = page.evaluate("window.habsom.frames")
        page.screenshot(path=str(tmp_path / "view.png"))
        # the slider shows any presentation of the finished run
        page.evaluate(
            "() => { const s = document.getElementById('slider'); s.value = '100';"
            " s.dispatchEvent(new Event('input')); }"
        )
        at100 = page.evaluate(_STATE)
        page.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 0
    finally:
        proc.kill()

    # it updated while the replay ran: more points and another heat map, before the end
    live = [s for s in snaps if s["z"] is not None]
    assert len(live) >= 2, "the page saw the run only once it had ended"
    first, last = live[0], live[-1]
    assert first["n"] < last["n"] < 360
    assert len(first["y"]) == first["n"] and first["z"] != last["z"]

    # the values on the page are the stream's: novelty as in the run's CSV, the last heat map
    # the model's efficacy as saved when the run ended
    t = read_csv(table)
    assert final["n"] == len(t.data) == 360
    np.testing.assert_array_equal(final["y"], t.column("novelty"))
    np.testing.assert_allclose(final["x"], t.column("time_s") - t.column("time_s")[0], atol=1e-6)
    np.testing.assert_allclose(
        final["z"],
        load_state(state).efficacy,  # type: ignore[attr-defined]
        rtol=0,
        atol=1e-12,
    )
    for s in live:  # every snapshot is a prefix of the stream
        np.testing.assert_array_equal(s["y"], t.column("novelty")[: s["n"]])
    assert at100["now"] == t.column("novelty")[100]
    assert at100["z"] == frames[100]["map"]["z"] != final["z"]
    # the live run's scans are drawn at the laser's bearings, none behind the robot
    assert {f["scan"]["bearings"] for f in frames} == {"measured"}
    assert max(abs(a) for f in frames for a in f["scan"]["theta"]) < 120
    assert (tmp_path / "view.png").read_bytes()[:8] == PNG


def _serve(tmp: Path, *args: str) -> tuple[subprocess.Popen[str], str]:
    return start([str(HABSOM), "view", *args, "--port", "0"], VIEW_AT, tmp)


def test_view_of_a_finished_log_and_of_a_score_output_has_a_slider(
    tmp_path: Path, browser: Any
) -> None:
    table, scored = tmp_path / "n.csv", tmp_path / "n.mcap"
    for out in (table, scored):  # in this process: the view is what runs apart
        r = CliRunner().invoke(app, ["score", str(BAG), "--out", str(out)])
        assert r.exit_code == 0, r.output
    want = read_csv(table).column("novelty")
    procs = [_serve(tmp_path, str(BAG)), _serve(tmp_path, str(scored))]
    scans: list[dict[str, Any]] = []
    try:
        got = []
        for _, url in procs:
            page = browser.new_page()
            page.goto(url)
            page.wait_for_function("window.habsom.ended", timeout=60_000)
            assert page.is_visible("#slider")
            page.evaluate(
                "() => { const s = document.getElementById('slider'); s.value = '50';"
                " s.dispatchEvent(new Event('input')); }"
            )
            got.append((page.evaluate(_STATE), page.evaluate("window.habsom.frames")))
            scans.append(page.evaluate(_SCAN))
            page.close()
    finally:
        for proc, _ in procs:
            proc.send_signal(signal.SIGTERM)
            proc.wait(timeout=30)
    (log_state, log_frames), (out_state, out_frames) = got
    # the log, scored now, gives the score command's novelty, and a map at every presentation
    np.testing.assert_array_equal(log_state["y"], want)
    assert log_state["now"] == want[50]
    assert log_state["z"] == log_frames[50]["map"]["z"] != log_frames[-1]["map"]["z"]
    # the score output gives its novelty (float32 in the MCAP) and its final map
    np.testing.assert_allclose(out_state["y"], want, rtol=1e-6)
    assert out_frames[50]["map"]["z"] == out_frames[-1]["map"]["z"] == out_state["z"]
    np.testing.assert_allclose(out_state["z"], log_frames[-1]["map"]["z"], atol=1e-6)
    # both draw the laser's 16 sectors where they were measured, over its 239 degrees
    for frames, drawn in ((log_frames, scans[0]), (out_frames, scans[1])):
        scan = frames[50]["scan"]
        assert scan["bearings"] == "measured" and len(scan["theta"]) == 16
        assert -120 < min(scan["theta"]) < -110 and 110 < max(scan["theta"]) < 120
        assert "239° field of view" in drawn["title"], drawn["title"]
        assert min(drawn["wedge"]) == pytest.approx(scan["fov"][0])
        assert max(drawn["wedge"]) == pytest.approx(scan["fov"][1])
