"""What one pass of the robot presents to the filter, and where passes come from.

A :class:`ScanPass` is the filter-independent part of a trial: the robot's route does not depend
on the novelty filter, so each pass is simulated once per seed and presented to every filter
configuration (paper, variant, ablations) that needs it. This keeps the comparisons paired:
two configurations see exactly the same scans.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from habsom.experiments.errors import ExperimentError

__all__ = ["ENVIRONMENTS", "ScanPass", "ScanPassSource", "sim_source", "substituted"]

#: The ablation corridors (``NAME.toml``), loaded by :func:`sim_source` by ``NAME``.
ENVIRONMENTS = Path(__file__).with_name("environments")


@dataclass(frozen=True)
class ScanPass:
    """The scans of one pass of the robot through an environment, before any filter sees them.

    Attributes
    ----------
    env : str
        Environment name ("A", "B", "A*", "control").
    seed : int
        The simulator's seed (start offset and sensor noise).
    distance_m : ndarray of shape (n,)
        Distance travelled at each presentation (m).
    inputs : ndarray of shape (n, 16)
        The filter's inputs (thresholded, normalised, inverted sonar readings).
    labels : tuple of tuple of str
        Feature names visible at each scan; ``()`` is plain wall.
    kinds : mapping of str to str
        The environment's features: name -> kind ("door", "crack", "open_door", ...).
    """

    env: str
    seed: int
    distance_m: NDArray[np.float64]
    inputs: NDArray[np.float64]
    labels: tuple[tuple[str, ...], ...]
    kinds: Mapping[str, str]

    def __post_init__(self) -> None:
        n = self.inputs.shape[0]
        if self.distance_m.shape != (n,) or len(self.labels) != n:
            raise ExperimentError(
                f"pass in {self.env!r}: {n} inputs, {self.distance_m.shape} distances and "
                f"{len(self.labels)} labels do not match"
            )


#: ``source(env, seed) -> ScanPass``: one pass of the robot through an environment.
ScanPassSource = Callable[[str, int], ScanPass]


@lru_cache(maxsize=8)
def _environment(name: str) -> Any:
    from habsom.sim import load_environment

    ablation = ENVIRONMENTS / f"{name}.toml"
    return load_environment(ablation if ablation.is_file() else name)


def sim_source(env: str, seed: int) -> ScanPass:
    """One 10 m pass through an environment, from habsom's simulator (defaults).

    ``env``: a shipped environment ("A", "B", "A*", "control") or an ablation corridor of
    :data:`ENVIRONMENTS` by its file name without ``.toml`` ("A-unique").
    """
    from habsom.sim import run_trial

    e = _environment(env)
    t = run_trial(e, seed=seed)
    return ScanPass(
        env=env,
        seed=seed,
        distance_m=np.asarray(t.distance_m, dtype=np.float64),
        inputs=np.ascontiguousarray(t.inputs, dtype=np.float64),
        labels=tuple(tuple(lab) for lab in t.labels),
        kinds=dict(e.features),
    )


def substituted(source: ScanPassSource, environments: Mapping[str, str]) -> ScanPassSource:
    """``source`` with the environments named in ``environments`` replaced (same seeds).

    The passes keep the protocol's environment name (``env``), so a trial in "A" run in
    "A-unique" is still trial N1 of corridor A; the start offset and sensor noise follow from
    the same seed as the shipped corridor's pass (a paired comparison).
    """
    if not environments:
        return source
    table = dict(environments)

    def src(env: str, seed: int) -> ScanPass:
        if env not in table:
            return source(env, seed)
        return replace(source(table[env], seed), env=env)

    return src
