"""Environment-level novelty: a model learned in one environment and frozen scores its own
environment below another, on the simulator and on the shipped real laser log.

A reference is learned and saved, then every log is scored against it without learning
(``habsom score REF --save ref.npz``, then ``--state ref.npz --no-learn``). The recommended
configuration is the mismatch readout (it reads how far a scan lies from the map, whatever
the reference's habituation); the paper's efficacy readout works frozen only from a
reference learned without forgetting (with forgetting its efficacies remember only the last
scans of the reference log), and so does the combined readout.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from habsom.io import ScanLog
from habsom.io.formats import read_log
from habsom.pipeline import ScoreConfig, score_log
from habsom.sim import run_trial

ROOT = Path(__file__).resolve().parents[2]
BAG = ROOT / "data/ros-laserscan/scan_tools_demo_big.bag"
UCI = ROOT / "data/uci-wall-following/sensor_readings_24.data"

#: (readout, forgetting while the reference learns): the recommended configuration (with
#: and without forgetting: the mismatch does not depend on it), the paper's, the combined.
CONFIGS = [
    ("mismatch", True),
    ("mismatch", False),
    ("efficacy", False),
    ("combined", False),
]


def trials(env: str, seeds: range) -> ScanLog:
    """The simulator's trials in ``env``, one after the other, as a log of ranges."""
    return ScanLog(np.concatenate([run_trial(env, seed=s).ranges for s in seeds]), "ranges")


@pytest.fixture(scope="module")
def sim_logs() -> dict[str, ScanLog]:
    """Corridor A to learn (five trials), and held-out trials of A, B and the control hall."""
    logs = {"learn": trials("A", range(5))}
    logs.update({env: trials(env, range(100, 102)) for env in ("A", "B", "control")})
    return logs


def reference(log: ScanLog, novelty: str, forget: bool, path: Path, model: str = "som") -> Path:
    """Learn ``log`` (a fresh model, by default the paper's filter, with this readout) and
    save the state."""
    learnt = score_log(log, ScoreConfig(model=model, novelty=novelty, forget=forget))
    learnt.model.save(path)
    return path


def frozen_mean(state: Path, log: ScanLog | Path, ring: int | None = None) -> float:
    """Mean novelty of ``log`` against the saved ``state``, learning nothing (``ring``:
    resample a sonar ring onto this many sensors)."""
    r = score_log(log, ScoreConfig(state=state, learn=False, ring=ring))
    return float(np.mean(r.novelty))


@pytest.mark.slow
@pytest.mark.parametrize(("novelty", "forget"), CONFIGS)
def test_sim_own_environment_least_novel(
    tmp_path: Path, sim_logs: dict[str, ScanLog], novelty: str, forget: bool
) -> None:
    ref = reference(sim_logs["learn"], novelty, forget, tmp_path / "a.npz")
    mean = {env: frozen_mean(ref, sim_logs[env]) for env in ("A", "B", "control")}
    assert mean["A"] < mean["B"], mean
    assert mean["A"] < mean["control"], mean


@pytest.mark.slow
def test_sim_gwr_own_environment_least_novel(tmp_path: Path, sim_logs: dict[str, ScanLog]) -> None:
    """The recommended configuration holds for the GWR too."""
    ref = reference(sim_logs["learn"], "mismatch", True, tmp_path / "g.npz", model="gwr")
    mean = {env: frozen_mean(ref, sim_logs[env]) for env in ("A", "B", "control")}
    assert mean["A"] < mean["B"] and mean["A"] < mean["control"], mean


@pytest.mark.slow
def test_sim_frozen_run_changes_nothing(tmp_path: Path, sim_logs: dict[str, ScanLog]) -> None:
    """A frozen run neither learns nor habituates nor forgets: the same log twice gives the
    same numbers, and the state left is the state read."""
    ref = reference(sim_logs["learn"], "efficacy", True, tmp_path / "a.npz")
    config = ScoreConfig(state=ref, learn=False)
    first = score_log(sim_logs["B"], config)
    again = score_log(sim_logs["B"], config)
    assert np.array_equal(first.novelty, again.novelty)
    before = np.load(ref)
    first.model.save(tmp_path / "after.npz")
    after = np.load(tmp_path / "after.npz")
    for name in before.files:
        assert np.array_equal(before[name], after[name]), name


@pytest.fixture(scope="module")
def bag_halves() -> tuple[ScanLog, ScanLog]:
    """The shipped real laser log (16 sectors), cut in two halves in time."""
    log = read_log(BAG)
    h = len(log.values) // 2
    return ScanLog(log.values[:h], "ranges"), ScanLog(log.values[h:], "ranges")


@pytest.mark.slow
@pytest.mark.parametrize(("novelty", "forget"), CONFIGS)
def test_real_log_second_half_below_other_logs(
    tmp_path: Path, bag_halves: tuple[ScanLog, ScanLog], novelty: str, forget: bool
) -> None:
    """The bag's first half learned: its second half scores below another robot's log of
    another building (the UCI wall-following log, its 24 sonars resampled onto 16) and
    below a simulated corridor."""
    first, second = bag_halves
    ref = reference(first, novelty, forget, tmp_path / "half.npz")
    own = frozen_mean(ref, second)
    uci = frozen_mean(ref, UCI, ring=16)
    corridor = frozen_mean(ref, trials("A", range(100, 102)))
    assert own < uci, (own, uci)
    assert own < corridor, (own, corridor)
