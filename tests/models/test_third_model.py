"""A third model is a folder: a toy model in a package of its own, registered through the
registry alone (an entry point in the group ``habsom.models``), passes the conformance suite,
is scored by ``habsom score --model toy``, drawn by ``habsom show-map`` and listed by the
benchmark, with no edit to habsom."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import habsom
from habsom.core.protocol import HasPicture, NoveltyModel
from habsom.models import registry
from tests.models import conformance as C

#: The toy: ``units`` loose units, the nearest wins, its efficacy habituates (Stanley's step)
#: and the others recover; the novelty is the winner's efficacy before the update.
TOY = '''
"""A toy habsom model: the nearest of a few loose units wins and habituates."""

import numpy as np

from habsom.core.habituation import HABITUATION_PARAMS, HabituationParams
from habsom.core.inputs import INPUT_LIMIT, as_array, as_float, bad_values_message
from habsom.core.params import Interval, Param, check_value
from habsom.core.picture import GRAPH_VIEW, draw_graph, graph_frame, graph_layout
from habsom.core.protocol import Trace
from habsom.errors import InputError, ParameterError

OWN = (
    Param("units", "number of units", (Interval(int, 1, 1000),), fixed=True),
    Param("eta", "learning rate of the winner", (Interval(float, 0, 1),)),
)


class Toy:
    name = "toy"
    PARAMS = (*OWN, *HABITUATION_PARAMS)

    def __init__(self, dim, *, seed=None, units=5, eta=0.3, **habituation):
        self.h = HabituationParams(**habituation)
        for p, v in zip(OWN, (units, eta)):
            check_value(p, v)
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.dim, self.units, self.eta = int(dim), int(units), float(eta)
        self.w, self.y = rng.random((units, dim)), np.full(units, self.h.y0)
        self.n_learned, self.last_winner = 0, None

    @classmethod
    def test_params(cls):
        return [{"units": 4}, {"units": 2, "eta": 0.0, "tau_winner": 5.0}]

    def _bad(self, a, what):
        if not np.isfinite(a).all() or (np.abs(a) > INPUT_LIMIT).any():
            raise InputError(bad_values_message(a, what))

    def check_batch(self, X):
        A = as_array(X, "batch", ndim=2)
        if A.shape[1] != self.dim:
            raise InputError(f"batch must have {self.dim} columns, got shape {A.shape}")
        self._bad(A, "batch")
        return A

    def _one(self, v, learn, forget):
        d = np.sqrt(((self.w - v) ** 2).sum(axis=1))
        c = int(np.argmin(d))
        e, h = float(self.y[c]), self.h
        if learn:
            self.w[c] += self.eta * (v - self.w[c])
            if forget:
                self.y += (h.alpha * (h.y0 - self.y)) / h.tau_recover
            self.y[c] = e + (h.alpha * (h.y0 - e) - 1.0) / h.tau_winner
            self.n_learned += 1
        self.last_winner = c
        return e, c, float(d[c]), e

    def step(self, x, *, learn=True, forget=True):
        v = as_float(x, "scan")
        if v.shape != (self.dim,):
            raise InputError(f"scan must have shape ({self.dim},), got {v.shape}")
        self._bad(v, "scan")
        return self._one(v, learn, forget)[0]

    def trace(self, X, *, learn=True, forget=True):
        rows = [self._one(v, learn, forget) for v in self.check_batch(X)]
        n, c, d, e = (np.array([r[k] for r in rows], dtype=float) for k in range(4))
        return Trace(novelty=n, winners=c.astype(np.int64), distance=d, efficacy=e)

    def process(self, X, *, learn=True, forget=True, return_winners=False):
        t = self.trace(X, learn=learn, forget=forget)
        return (t.novelty, t.winners) if return_winners else t.novelty

    def score(self, X):
        return self.trace(X, learn=False).novelty

    def state_arrays(self):
        return {"weights": self.w.copy(), "efficacy": self.y.copy()}

    def state_meta(self):
        p = {"units": self.units, "eta": self.eta, **self.h.__dict__}
        return {"dim": self.dim, "n_learned": self.n_learned, "params": p}

    @classmethod
    def from_state(cls, meta, arrays):
        try:
            m = cls(meta["dim"], **meta["params"])
        except (TypeError, KeyError, ParameterError) as exc:
            raise ValueError(f"state: bad metadata ({exc})") from None
        n = meta.get("n_learned")
        if not isinstance(n, int) or n < 0:
            raise ValueError(f"state: n_learned={n!r} must be a count")
        for k, shape in (("weights", m.w.shape), ("efficacy", m.y.shape)):
            a = arrays.get(k)
            if a is None or a.dtype != np.float64 or a.shape != shape or not np.isfinite(a).all():
                raise ValueError(f"state: {k} must be finite float64 of shape {shape}")
        m.w, m.y, m.n_learned = arrays["weights"].copy(), arrays["efficacy"].copy(), n
        return m

    def copy(self):
        return Toy.from_state(self.state_meta(), self.state_arrays())

    def with_params(self, **changes):
        meta = self.state_meta()
        if set(changes) - {p.name for p in self.PARAMS} or "units" in changes:
            raise ParameterError(f"unknown parameter(s) {sorted(changes)} (units is fixed)")
        meta["params"].update(changes)
        return Toy.from_state(meta, self.state_arrays())

    def reset_habituation(self):
        self.y[:] = self.h.y0

    def save(self, path):
        from habsom.state import save_state

        save_state(path, self)

    def map_layout(self, winners=None):
        ids, none = np.arange(self.units), np.zeros((0, 2), dtype=np.int64)
        return graph_layout(self.name, self.w, ids, none, self.y, winners)

    def draw_map(self, plt, layout):
        return draw_graph(plt, layout, "toy")

    def view_header(self):
        return {"kind": GRAPH_VIEW}

    def view_frame(self):
        return graph_frame(self.map_layout())
'''


@pytest.fixture
def plugin(tmp_path: Path) -> Path:
    """A package ``toyhab`` and its distribution's metadata, declaring the entry point."""
    root = tmp_path / "site"
    (root / "toyhab").mkdir(parents=True)
    (root / "toyhab" / "__init__.py").write_text(textwrap.dedent(TOY).lstrip())
    info = root / "toyhab-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: toyhab\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[habsom.models]\ntoy = toyhab:Toy\n")
    return root


@pytest.fixture
def toy(plugin: Path, monkeypatch: pytest.MonkeyPatch) -> Any:
    """The toy, registered in this process by discovering its entry point."""
    monkeypatch.syspath_prepend(str(plugin))
    monkeypatch.setattr(registry, "MODELS", dict(registry.MODELS))
    assert "toy" not in registry.MODELS
    registry.discover()
    assert registry.MODELS["toy"] == "toyhab:Toy"
    return registry.model_class("toy")


def test_the_toy_passes_the_conformance_suite(toy: Any) -> None:
    m = registry.make_model("toy", 4, seed=0)
    assert isinstance(m, NoveltyModel) and isinstance(m, HasPicture)
    names = []
    for params in toy.test_params():
        for check in C.yield_checks(toy, params):
            C.run(check, toy, params)
            names.append(check.__name__)
    assert set(names) == {c.__name__ for c in C.CHECKS}  # the toy has no reference


def test_register_refuses_a_clash_and_a_malformed_target(toy: Any) -> None:
    registry.register("toy", "toyhab:Toy")  # the same again is fine
    with pytest.raises(habsom.ParameterError, match="already registered"):
        registry.register("toy", "elsewhere:Toy")
    with pytest.raises(habsom.ParameterError, match="module:Class"):
        registry.register("bad", "no-colon")


def _run(plugin: Path, *args: str) -> subprocess.CompletedProcess[str]:
    src = Path(habsom.__file__).parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), str(src)])}
    return subprocess.run(
        [sys.executable, *args], env=env, capture_output=True, text=True, timeout=300
    )


def test_the_toy_is_scored_drawn_and_benchmarked(plugin: Path, tmp_path: Path) -> None:
    R = np.random.default_rng(3).uniform(0.2, 5.0, (80, 16))
    log = tmp_path / "in.csv"
    head = ",".join(f"range_{i}" for i in range(16))
    log.write_text(head + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in R) + "\n")
    out, state, png = tmp_path / "out.csv", tmp_path / "toy.npz", tmp_path / "toy.png"
    cli = ["-c", "import sys; from habsom.cli import main; sys.argv[0] = 'habsom'; main()"]
    res = _run(
        plugin, *cli, "score", str(log), "--model", "toy", "--param", "eta=0.5",
        "--param", "tau_winner=5", "--seed", "1", "--out", str(out), "--save", str(state),
    )  # fmt: skip
    assert res.returncode == 0, res.stdout + res.stderr
    res = _run(plugin, *cli, "show-map", str(state), "--log", str(log), "--out", str(png))
    assert res.returncode == 0, res.stdout + res.stderr
    assert png.stat().st_size > 1000
    code = (
        "import json, sys, numpy as np\n"
        "from habsom.evaluation.detectors import DETECTORS\n"
        "from habsom.state import load_state\n"
        "from habsom.io import read_csv\n"
        "d = DETECTORS['toy'].build(0)\n"
        "d.fit(np.random.default_rng(0).random((30, 4)))\n"
        "m = load_state(sys.argv[1])\n"
        "print(json.dumps({'detectors': list(DETECTORS), 'eta': m.eta, 'tau': m.h.tau_winner,\n"
        "  'n': m.n_learned, 'novelty': read_csv(sys.argv[2]).column('novelty').tolist(),\n"
        "  'scored': d.score(np.zeros((2, 4))).tolist()}))\n"
    )
    res = _run(plugin, "-c", code, str(state), str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    got = json.loads(res.stdout)
    assert "toy" in got["detectors"] and "gwr-combined" in got["detectors"]
    assert (got["eta"], got["tau"]) == (0.5, 5.0) and got["n"] == len(R)
    assert len(got["scored"]) == 2
    assert got["novelty"][0] == 1.0 and min(got["novelty"]) < 1.0  # it habituated
