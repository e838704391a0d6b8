"""Long work shows progress without a terminal too: a line every few seconds."""

from __future__ import annotations

from habsom.cli._common import console
from habsom.cli._progress import Shown


def test_without_a_terminal_a_line_comes_every_few_seconds_and_no_more() -> None:
    assert not console.is_terminal  # pytest captures stderr
    now = [100.0]
    shown = Shown(every_s=5.0, clock=lambda: now[0])
    with console.capture() as cap:
        for t, done in [(100.0, 1), (103.0, 2), (105.5, 3), (106.0, 4), (111.0, 5)]:
            now[0] = t
            shown.update("logs", done, 40)
        now[0] = 117.0
        shown.step("scoring")(7, 0)  # a total not known yet
        now[0] = 130.0
        shown.update("logs", 40, 40)  # done: the command's summary says it
        shown.stop()
    assert cap.get().splitlines() == ["logs: 3 of 40", "logs: 5 of 40", "scoring: 7"]


def test_a_note_says_what_was_done_last() -> None:
    now = [0.0]
    shown = Shown(every_s=1.0, clock=lambda: now[0])
    with console.capture() as cap:
        now[0] = 2.0
        shown.update("3 detectors x 2 scenarios x 1 seeds", 1, 2, "done: object seed 0")
    assert cap.get().strip() == "3 detectors x 2 scenarios x 1 seeds: 1 of 2 (done: object seed 0)"
