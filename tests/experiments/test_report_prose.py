"""The report's sentences follow its numbers: flip a number, the conclusion flips."""

from __future__ import annotations

from habsom.experiments.claims import ClaimResult
from habsom.experiments.report import _exp2_notes, _rehearsal_section

BASE = {
    "habituated_units": 37.0,
    "neighbour_ratio": 0.4,
    "open_door_units": 6.0,
    "open_door_winner_y": 0.1,
    "wins_per_unit_exp2a": 4.0,
    "open_door_first_L1": 0.2,
    "open_door_first_L3": 0.3,
    "closed_door_shared": 0.8,
    "a_features_shared": 0.75,
    "closed_door_rise_unrehearsed": 0.05,
    "closed_door_rise_rehearsed": -0.01,
    "a_features_rise_unrehearsed": 0.04,
    "a_features_rise_rehearsed": 0.0,
}


def _notes(**change: float) -> str:
    return "\n".join(
        _exp2_notes({**BASE, **change}, units=48, tau_recover=250.0, scans_per_trial=80.0)
    )


def test_counts_and_constants_come_from_the_run() -> None:
    text = _notes()
    assert "37 of 48 units" in text and "of 100" not in text
    assert "tau_recover = 250 presentations" in text and "one 80-scan pass" in text


def test_conclusions_follow_the_numbers() -> None:
    assert "not initially novel" in _notes()
    assert "is initially novel" in _notes(open_door_winner_y=0.7)
    assert "largely forgotten" in _notes()
    assert "partly kept" in _notes(open_door_first_L3=0.1)
    assert "rehearses the closed door." in _notes()
    assert "rehearses only part" in _notes(closed_door_shared=0.3)
    assert "rehearses them." in _notes() and "fewer than half of them" in _notes(
        a_features_shared=0.2
    )
    assert "Forgetting does work" in _notes()
    assert "not clearly stronger" in _notes(closed_door_rise_unrehearsed=-0.05)


def _claim(cid: str, passed: bool, change: float) -> ClaimResult:
    return ClaimResult(cid, "", "", "", {"change": change}, {}, passed, 1.0 if passed else 0.0)


def _section(ablation_passes: bool, reach0: float, reach1: float) -> str:
    ids = [
        f"{c}:{r}" for c in ("e2-door-learned", "e2-door-forgotten") for r in ("weights", "state")
    ]
    shipped = [_claim(i, False, 0.0) for i in ids]
    ablated = [_claim(i, ablation_passes and "forgotten" in i, 0.1) for i in ids]
    shares = {"s": {"reach0": 0.82, "reach1": 0.9}, "u": {"reach0": reach0, "reach1": reach1}}
    return "\n".join(_rehearsal_section(([("s", "u")], {"s": shipped, "u": ablated}, shares)))


def test_rehearsal_verdict_follows_the_numbers() -> None:
    wide = _section(False, 0.49, 0.9)
    assert (
        "did not hold" in wide
        and "only in its wider form" in wide
        and "perceptually distinct" in wide
    )
    assert "narrow form" in _section(True, 0.49, 0.9)
    neither = _section(False, 0.9, 0.3)
    assert "Neither form" in neither and "does not make door_2 more distinct" in neither
