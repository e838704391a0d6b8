"""The paper's experiments as sequences of trials, for one seed.

Experiment 1 (forgetting off; Marsland et al. 2000, section 5.1): a randomly initialised
filter learns corridor A in learning trials, each followed by a non-learning trial
(``L1 N1 L2 N2 L3 N3``), then tries corridor B without learning (``B``). The control: a fresh
filter learns the control environment (``C1 C2 C3``), then tries B (``B``).

Experiment 2 (forgetting on; section 5.2), from what was learned in A: a non-learning trial
in A (``N0``), then (a) learning trials in A* each followed by a non-learning trial in A, or
(b) learning trials in B each followed by a non-learning trial in A. "The network weights
learned when exploring environment A were used" has two readings, both run:

``weights``
    the weights of Experiment 1's filter, every efficacy back at ``y0``;
``state``
    Experiment 1's filter as it stands, efficacies included.

Every random choice follows from one integer seed: the filters' initial weights and each
pass's start offset and sensor noise (:func:`trial_seed`).
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from habsom.core.place import PlaceMemory
from habsom.core.protocol import Neighbourhood, NoveltyModel
from habsom.experiments.trials import ScanPass, ScanPassSource, substituted
from habsom.experiments.variants import Variant
from habsom.models.registry import make_model as make
from habsom.models.registry import takes

__all__ = [
    "EXPERIMENTS",
    "READINGS",
    "Learner",
    "NoveltyTrace",
    "SeedResult",
    "make_model",
    "reset_habituation",
    "run_seed",
    "trial_seed",
]

#: The two readings of "the network weights learned when exploring environment A were used".
READINGS = ("weights", "state")

#: Experiment keys of a :class:`SeedResult`, in the report's order.
EXPERIMENTS = (
    "exp1",
    "control",
    "exp2a/weights",
    "exp2a/state",
    "exp2b/weights",
    "exp2b/state",
)


@dataclass(frozen=True)
class NoveltyTrace:
    """The novelty of each scan of one pass, as one trial of an experiment presented it.

    ``name`` is the trial's name in its experiment (``"L1"``, ``"N1"``, ``"B"``, ...).
    """

    name: str
    env: str
    learn: bool
    forget: bool
    distance_m: NDArray[np.float64]
    novelty: NDArray[np.float64]
    labels: tuple[tuple[str, ...], ...]
    kinds: Mapping[str, str]
    winners: NDArray[np.int64]


@dataclass(frozen=True)
class SeedResult:
    """All experiments of one seed for one variant, keyed as in :data:`EXPERIMENTS`."""

    variant: str
    seed: int
    experiments: Mapping[str, tuple[NoveltyTrace, ...]]
    weights_after_exp1: NDArray[np.float64]
    efficacy_after_exp1: NDArray[np.float64]

    def trial(self, experiment: str, name: str) -> NoveltyTrace:
        """The trial called ``name`` in ``experiment``."""
        for t in self.experiments[experiment]:
            if t.name == name:
                return t
        raise KeyError(f"no trial {name!r} in {experiment!r}")


def trial_seed(seed: int, stream: str, index: int) -> int:
    """A 32-bit seed for item ``index`` of a named ``stream`` of seed ``seed`` (stable).

    >>> trial_seed(0, "exp1", 0) == trial_seed(0, "exp1", 0) != trial_seed(0, "exp1", 1)
    True
    """
    ss = np.random.SeedSequence([int(seed), zlib.crc32(stream.encode()), int(index)])
    return int(ss.generate_state(1)[0])


def make_model(v: Variant, dim: int, rows: int, cols: int, seed: int) -> NoveltyModel:
    """A fresh model of variant ``v`` by its registry name: on a ``rows x cols`` map when
    the model has a map size (its table declares ``rows`` and ``cols``), with its own
    defaults, then ``v.params``."""
    size = {k: n for k, n in (("rows", rows), ("cols", cols)) if takes(v.model, k)}
    return make(v.model, dim, seed=seed, **{**size, **dict(v.params)})


def reset_habituation(model: NoveltyModel) -> None:
    """Every efficacy of ``model`` back at its resting value (weights and topology kept)."""
    model.reset_habituation()


class Learner:
    """A model going through trials under a variant (its radius schedule applied).

    Parameters
    ----------
    filt : NoveltyModel
        The model; it is changed by learning trials.
    variant : Variant
        Supplies the radius schedule, and whether the readout is place-aware
        (:attr:`Variant.place`).
    learned_trials : int, default=0
        Learning trials the filter has already been through.
    memory : PlaceMemory, optional
        The place memory beside the filter; a fresh one where the variant is place-aware
        and none is given.
    """

    def __init__(
        self,
        filt: NoveltyModel,
        variant: Variant,
        learned_trials: int = 0,
        memory: PlaceMemory | None = None,
    ) -> None:
        self.filt = filt
        self.variant = variant
        self.learned_trials = learned_trials
        #: The place memory beside the filter (a place-aware variant's), else ``None``.
        self.memory = memory
        if memory is None and variant.place is not None:
            self.memory = PlaceMemory.for_model(filt)

    def copy(self) -> Learner:
        """An independent copy (filter and place memory included)."""
        memory = None if self.memory is None else self.memory.copy()
        return Learner(self.filt.copy(), self.variant, self.learned_trials, memory)

    def reset_habituation(self) -> None:
        """Every efficacy back at rest: the filter's, and the place synapses (a fresh place
        memory)."""
        reset_habituation(self.filt)
        if self.memory is not None:
            self.memory = PlaceMemory.for_model(self.filt)

    def run_pass(self, name: str, p: ScanPass, *, learn: bool, forget: bool) -> NoveltyTrace:
        """Present pass ``p`` in order as trial ``name``; learning trials update the filter."""
        if learn:
            r = self.variant.radius_for(self.learned_trials)
            f = self.filt
            if r is not None and isinstance(f, Neighbourhood) and r != f.radius:
                self.filt = f.with_params(radius=r)
        novelty, winners = self.filt.process(
            p.inputs, learn=learn, forget=forget, return_winners=True
        )
        if self.memory is not None and self.variant.place is not None:
            from habsom.core.place_novelty import combine

            along = p.distance_m - p.distance_m[0]  # the distance along the trial
            here = self.memory.process(winners, along, learn=learn, forget=forget)
            novelty = combine(self.variant.place, novelty, here)
        if learn:
            self.learned_trials += 1
        return NoveltyTrace(
            name, p.env, learn, forget and learn, p.distance_m, novelty, p.labels, p.kinds, winners
        )


def _passes(source: ScanPassSource, seed: int, stream: str, envs: Sequence[str]) -> list[ScanPass]:
    return [source(env, trial_seed(seed, stream, i)) for i, env in enumerate(envs)]


def _plan(n_learning: int) -> dict[str, list[tuple[str, str, bool]]]:
    """``(trial name, environment, learn)`` of each experiment (Experiment 2 per task)."""
    k = range(1, n_learning + 1)
    exp1 = [t for i in k for t in ((f"L{i}", "A", True), (f"N{i}", "A", False))]
    exp1.append(("B", "B", False))
    control = [(f"C{i}", "control", True) for i in k] + [("B", "B", False)]
    exp2 = {}
    for task, env in (("exp2a", "A*"), ("exp2b", "B")):
        seq = [("N0", "A", False)]
        seq += [t for i in k for t in ((f"L{i}", env, True), (f"N{i}", "A", False))]
        exp2[task] = seq
    return {"exp1": exp1, "control": control, **exp2}


def run_seed(
    seed: int,
    source: ScanPassSource,
    variants: Sequence[Variant],
    *,
    n_learning: int = 3,
    rows: int = 10,
    cols: int = 10,
) -> list[SeedResult]:
    """Run every experiment of one seed for each variant, on the same passes.

    Parameters
    ----------
    seed : int
        Seeds the filters' initial weights and every pass (start offset, sensor noise).
    source : ScanPassSource
        ``source(env, seed) -> ScanPass``: the simulator, or a synthetic stand-in in tests.
    variants : sequence of Variant
        Configurations to run; all see identical passes and identical initial weights (those
        that swap a corridor see its passes from the same seeds instead).
    n_learning : int, default=3
        Learning trials per experiment (the paper: three).
    rows, cols : int, default=10
        Map size (the paper: 10 x 10).

    Returns
    -------
    list of SeedResult
        One per variant, in order.
    """
    plan = _plan(n_learning)
    by_envs: dict[tuple[tuple[str, str], ...], dict[str, list[ScanPass]]] = {}
    out = []
    for v in variants:
        envs = tuple(sorted(v.environments.items()))
        if envs not in by_envs:
            src = substituted(source, v.environments)
            by_envs[envs] = {
                key: _passes(src, seed, key, [e for _, e, _ in seq]) for key, seq in plan.items()
            }
        passes = by_envs[envs]
        dim = passes["exp1"][0].inputs.shape[1]
        a = Learner(make_model(v, dim, rows, cols, trial_seed(seed, "filter", 0)), v)
        c = Learner(make_model(v, dim, rows, cols, trial_seed(seed, "filter", 1)), v)
        exps: dict[str, tuple[NoveltyTrace, ...]] = {}
        exps["exp1"] = tuple(
            a.run_pass(name, p, learn=learn, forget=v.exp1_forget)
            for (name, _, learn), p in zip(plan["exp1"], passes["exp1"], strict=True)
        )
        exps["control"] = tuple(
            c.run_pass(name, p, learn=learn, forget=v.exp1_forget)
            for (name, _, learn), p in zip(plan["control"], passes["control"], strict=True)
        )
        w_exp1, y_exp1 = a.filt.weights, a.filt.efficacy  # type: ignore[attr-defined]
        for task in ("exp2a", "exp2b"):
            for reading in READINGS:
                learner = a.copy()
                if reading == "weights":
                    learner.reset_habituation()
                exps[f"{task}/{reading}"] = tuple(
                    learner.run_pass(name, p, learn=learn, forget=True)
                    for (name, _, learn), p in zip(plan[task], passes[task], strict=True)
                )
        out.append(SeedResult(v.name, seed, exps, w_exp1, y_exp1))
    return out
