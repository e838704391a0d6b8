"""Pictures of a saved model: the numbers behind them, and `habsom show-map` as a user meets it."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from habsom import NoveltyFilter
from habsom.cli.app import app
from habsom.models.registry import make_model
from habsom.models.som.picture import umatrix
from habsom.viz.mapview import hits, map_layout, pca_2d

runner = CliRunner()
PNG = b"\x89PNG\r\n\x1a\n"


def _naive_umatrix(w: np.ndarray) -> np.ndarray:
    rows, cols, _ = w.shape
    out = np.zeros((rows, cols))
    for r in range(rows):
        for c in range(cols):
            d = [
                np.linalg.norm(w[r, c] - w[rr, cc])
                for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1))
                if 0 <= rr < rows and 0 <= cc < cols
            ]
            out[r, c] = np.mean(d) if d else 0.0
    return out


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 5), st.integers(1, 5), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_umatrix_is_the_mean_distance_to_grid_neighbours(
    rows: int, cols: int, dim: int, seed: int
) -> None:
    w = np.random.default_rng(seed).normal(size=(rows, cols, dim))
    np.testing.assert_allclose(umatrix(w), _naive_umatrix(w), rtol=1e-12, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 30), st.integers(2, 6), st.integers(0, 2**31 - 1))
def test_pca_keeps_distances_of_planar_points(n: int, dim: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    plane = rng.normal(size=(n, 2))
    basis, _ = np.linalg.qr(rng.normal(size=(dim, 2)))
    X = plane @ basis.T + rng.normal(size=dim)
    P, share = pca_2d(X)
    d_in = np.linalg.norm(X[:, None] - X[None], axis=2)
    d_out = np.linalg.norm(P[:, None] - P[None], axis=2)
    np.testing.assert_allclose(d_out, d_in, atol=1e-9)
    assert abs(sum(share) - 1.0) < 1e-9


def test_som_hits_count_the_winners_of_a_log() -> None:
    f = NoveltyFilter(16, rows=3, cols=4, seed=1)
    X = np.random.default_rng(2).uniform(size=(50, 16))
    winners = f.winners(X)
    h = hits(f, winners)
    assert h.shape == (3, 4) and int(h.sum()) == 50
    assert h.reshape(-1)[winners[0]] == int(np.sum(winners == winners[0]))


def test_gwr_layout_has_every_node_and_edge() -> None:
    g = make_model("gwr", 4, seed=0)
    X = np.random.default_rng(3).uniform(size=(300, 4))
    tr = g.trace(X)
    lay = map_layout(g, winners=g.trace(X[:40], learn=False).winners)
    n = g.n_nodes  # type: ignore[attr-defined]
    assert n > 2 and lay.positions is not None and lay.positions.shape == (n, 2)
    assert lay.edges is not None and lay.edges.shape[0] == g.edges.shape[0]  # type: ignore[attr-defined]
    assert lay.edges.size == 0 or (lay.edges.min() >= 0 and lay.edges.max() < n)
    assert lay.hits is not None and int(lay.hits.sum()) == 40
    assert tr.novelty.shape == (300,)


def _csv(path: Path, R: np.ndarray) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([f"sonar_{i}" for i in range(R.shape[1])])
        w.writerows(R.tolist())


def test_show_map_cli_for_som_with_and_without_a_log(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _csv(log, np.random.default_rng(0).uniform(0.2, 3.9, size=(60, 16)))
    state = tmp_path / "som.npz"
    r = runner.invoke(
        app, ["score", str(log), "--out", str(tmp_path / "n.csv"), "--save", str(state)]
    )
    assert r.exit_code == 0, r.output
    plain = tmp_path / "plain.png"
    r = runner.invoke(app, ["show-map", str(state), "--out", str(plain)])
    assert r.exit_code == 0, r.output
    assert "not in a state file" in r.output
    assert plain.read_bytes()[:8] == PNG
    withlog = tmp_path / "hits.png"
    r = runner.invoke(app, ["show-map", str(state), "--out", str(withlog), "--log", str(log)])
    assert r.exit_code == 0, r.output
    assert "not in a state file" not in r.output
    assert withlog.read_bytes()[:8] == PNG


def test_show_map_cli_for_gwr(tmp_path: Path) -> None:
    log = tmp_path / "log.csv"
    _csv(log, np.random.default_rng(1).uniform(0.2, 3.9, size=(80, 16)))
    state = tmp_path / "gwr.npz"
    r = runner.invoke(
        app,
        [
            "score",
            str(log),
            "--out",
            str(tmp_path / "n.csv"),
            "--model",
            "gwr",
            "--save",
            str(state),
        ],
    )
    assert r.exit_code == 0, r.output
    out = tmp_path / "g.png"
    r = runner.invoke(app, ["show-map", str(state), "--out", str(out), "--log", str(log)])
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == PNG


def test_show_map_refuses_a_file_that_is_not_a_state(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    r = runner.invoke(app, ["show-map", str(bad), "--out", str(tmp_path / "m.png")])
    assert r.exit_code == 2
    assert "error:" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "m.png").exists()
