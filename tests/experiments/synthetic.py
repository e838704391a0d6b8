"""A synthetic stand-in for the simulator: corridors as labelled sequences of input vectors.

Plain wall is one fixed 16-vector plus sensor noise; each feature is its own fixed vector
seen over a stretch of the route. Small and fast, with known answers, so the protocol and the
claims can be tested without the ray caster.
"""

from __future__ import annotations

import numpy as np

from habsom.experiments.trials import ScanPass

DIM = 16
_rng = np.random.default_rng(12345)
WALL = np.clip(0.6 * _rng.random(DIM), 0, 1)
_PATTERNS = {name: _rng.random(DIM) for name in ("crack", "door", "deep_door", "open_door", "ctrl")}
_PATTERNS["double_door"] = _rng.random(DIM)  # drawn last: the other patterns stay as they were

# environment -> list of (feature name, kind, pattern key, start m, end m)
ENVS: dict[str, list[tuple[str, str, str, float, float]]] = {
    "A": [
        ("crack", "crack", "crack", 1.0, 1.3),
        ("door_1", "door", "door", 4.0, 4.9),
        ("door_2", "door", "door", 7.0, 7.9),
    ],
    "A*": [
        ("crack", "crack", "crack", 1.0, 1.3),
        ("door_1", "door", "door", 4.0, 4.9),
        ("door_2", "open_door", "open_door", 7.0, 7.9),
    ],
    "B": [("door_1", "door", "deep_door", 3.0, 3.9), ("door_2", "door", "deep_door", 6.5, 7.4)],
    "control": [],
}
# The ablation corridors of habsom/experiments/environments: door_2 unlike the other doors.
ENVS["A-unique"] = [
    f if f[0] != "door_2" else ("door_2", "door", "double_door", 7.0, 7.9) for f in ENVS["A"]
]
ENVS["A_star-unique"] = ENVS["A*"]


def source(env: str, seed: int, *, length_m: float = 10.0, noise: float = 0.02) -> ScanPass:
    """A pass of ``length_m`` metres, a scan every 10 cm, start offset and noise from ``seed``."""
    rng = np.random.default_rng(seed)
    n = round(length_m / 0.1)
    d = 0.1 * np.arange(n, dtype=np.float64)
    pos = d + rng.uniform(0.0, 0.2)
    X = np.tile(WALL, (n, 1))
    labels: list[tuple[str, ...]] = [()] * n
    kinds = {}
    for name, kind, key, lo, hi in ENVS[env]:
        kinds[name] = kind
        m = (pos >= lo) & (pos < hi)
        X[m] = _PATTERNS[key]
        for i in np.flatnonzero(m):
            labels[i] = (name,)
    if env == "control":  # an open area: nothing like a corridor wall
        X = np.tile(_PATTERNS["ctrl"], (n, 1))
    X = np.clip(X + noise * rng.standard_normal(X.shape), 0.0, 1.0)
    return ScanPass(env, seed, d, X, tuple(labels), kinds)
