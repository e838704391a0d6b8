"""Small generated logs for the fleet tests: CSV, 16 sonar ranges, time and distance."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from habsom.io import write_csv

N_LOGS = 24


def make_log(path: Path, seed: int, n: int = 120) -> Path:
    """A CSV log of ``n`` scans: a corridor with an object part way along."""
    rng = np.random.default_rng(seed)
    base = rng.uniform(0.5, 3.5, 16)
    r = np.clip(base + rng.normal(0, 0.15, (n, 16)), 0.05, 5.0)
    k = int(rng.integers(n // 3, 2 * n // 3))
    r[k : k + 8, rng.integers(0, 16, 4)] = 0.2  # something new
    cols: dict[str, object] = {"time_s": 1.7e9 + seed * 1000 + np.arange(n) * 0.1}
    cols["distance_m"] = np.arange(n) * 0.05
    for i in range(16):
        cols[f"range_{i}"] = r[:, i]
    write_csv(path, cols)  # type: ignore[arg-type]
    return path


@pytest.fixture
def logs(tmp_path: Path) -> list[Path]:
    """``N_LOGS`` logs in two robots' folders (names repeat across folders)."""
    out = []
    for i in range(N_LOGS):
        d = tmp_path / "logs" / f"robot{i % 2}"
        d.mkdir(parents=True, exist_ok=True)
        out.append(make_log(d / f"run{i // 2}.csv", seed=i))
    return out
