"""Bags and MCAP written with rosbags score to the same novelty as the same scans as CSV."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from rosbags.typesys import Stores
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parent))
from bags import DT, T0, write_ranges, write_scans  # type: ignore[import-not-found]

from habsom.cli.app import app
from habsom.io import read_csv, read_log, write_csv
from habsom.io.rings import sectors

runner = CliRunner()


def rings(n: int = 60, k: int = 8, seed: int = 0) -> NDArray[np.float64]:
    """Sonar rings revisiting three places, float32-exact (ROS stores float32)."""
    rng = np.random.default_rng(seed)
    places = rng.uniform(0.2, 4.5, (3, k))
    r = places[rng.integers(3, size=n)] + rng.normal(0, 0.05, (n, k))
    return np.clip(r, 0.06, 4.9).astype(np.float32).astype(np.float64)


def score(path: Path, out: Path, *args: str) -> NDArray[np.float64]:
    res = runner.invoke(app, ["score", str(path), "--out", str(out), *args])
    assert res.exit_code == 0, res.output
    return read_csv(out).column("novelty")


def as_csv(tmp: Path, R: NDArray[np.float64], with_time: bool = True) -> Path:
    cols: dict[str, object] = {}
    if with_time:
        cols["time_s"] = (T0 + np.arange(len(R)) * DT) / 1e9
    cols.update({f"range_{j}": R[:, j] for j in range(R.shape[1])})
    p = tmp / "scans.csv"
    write_csv(p, cols)  # type: ignore[arg-type]
    return p


@pytest.mark.parametrize(
    ("ros", "layout", "storage", "store"),
    [
        ("1", "topics", "", Stores.ROS1_NOETIC),
        ("1", "frames", "", Stores.ROS1_NOETIC),
        ("2", "topics", "sqlite3", Stores.ROS2_HUMBLE),
        ("2", "frames", "mcap", Stores.ROS2_JAZZY),
        ("2", "frames", "sqlite3", Stores.ROS2_JAZZY),
    ],
)
def test_range_bags_score_like_csv(
    tmp_path: Path, ros: str, layout: str, storage: str, store: Stores
) -> None:
    R = rings()
    bag = tmp_path / ("b.bag" if ros == "1" else "b")
    write_ranges(bag, R, ros=ros, layout=layout, store=store, storage=storage or "sqlite3")
    log = read_log(bag)
    np.testing.assert_array_equal(log.values, R)
    nb = score(bag, tmp_path / "bag.csv")
    nc = score(as_csv(tmp_path, R), tmp_path / "csv.csv")
    np.testing.assert_array_equal(nb, nc)
    assert nb.min() < 0.5  # it learned something: the comparison is not of constants


def test_range_variants_without_embedded_definitions(tmp_path: Path) -> None:
    """A version-8 SQLite3 bag embeds no definitions: both Range variants still read."""
    R = rings(n=10)
    for store in (Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY):
        bag = tmp_path / store.name
        write_ranges(bag, R, ros="2", layout="frames", store=store, version=8)
        np.testing.assert_array_equal(read_log(bag).values, R)


@pytest.mark.parametrize(("ros", "storage"), [("1", ""), ("2", "sqlite3"), ("2", "mcap")])
def test_laserscan_bags_score_like_csv(tmp_path: Path, ros: str, storage: str) -> None:
    rng = np.random.default_rng(1)
    base = rng.uniform(0.3, 4.8, (3, 90))
    S = base[rng.integers(3, size=50)].astype(np.float32)
    S[:, ::7] = 0.0  # invalid beams
    S[:, 3::11] = np.inf
    bag = tmp_path / ("s.bag" if ros == "1" else "s")
    write_scans(bag, S, ros=ros, storage=storage or "sqlite3")
    R = sectors(S.astype(np.float64), 16, range_min=0.1, range_max=5.0)
    nb = score(bag, tmp_path / "bag.csv", "--sectors", "16")
    nc = score(as_csv(tmp_path, R), tmp_path / "csv.csv")
    np.testing.assert_array_equal(nb, nc)
    if storage == "mcap":  # the storage file inside the bag folder is a bare MCAP file
        (bare,) = bag.glob("*.mcap")
        nm = score(bare, tmp_path / "bare.csv", "--sectors", "16")
        np.testing.assert_array_equal(nm, nc)


def test_odometry_topic_every_metre(tmp_path: Path) -> None:
    R = rings(n=40)
    xy = np.column_stack([np.arange(40) * 0.03, np.zeros(40)])  # 3 cm a scan
    bag = tmp_path / "o.bag"
    write_ranges(bag, R, ros="1", odom=xy)
    out = tmp_path / "o.csv"
    res = runner.invoke(app, ["score", str(bag), "--out", str(out), "--every", "0.1"])
    assert res.exit_code == 0, res.output
    d = read_csv(out).column("distance_m")
    # one presentation at the start, then one each time a new 10 cm mark is passed
    np.testing.assert_array_equal(np.floor(d / 0.1 + 1e-9), np.arange(len(d)))
    assert len(d) == 1 + int(np.floor(xy[-1, 0] / 0.1 + 1e-9))
