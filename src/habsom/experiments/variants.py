"""Named filter configurations: the paper's exact filter, candidate variants, ablations.

A :class:`Variant` is a set of changes to the paper's filter, applied through the filter's
public parameters (:meth:`habsom.NoveltyFilter.with_params`), never by editing the filter:

* ``model``: the novelty model, by registry name (``"som"``, the paper's habituating SOM;
  ``"gwr"``, the Grow When Required network of Marsland, Shapiro & Nehmzow 2002);

* ``params``: constructor keywords that differ from the paper (``eta_neighbour``,
  ``tau_recover``, ``stimulus``, ...);
* ``radius_schedule``: the neighbourhood radius for the filter's first, second, ... learning
  trial (the last value holds afterwards), for a shrinking neighbourhood;
* ``exp1_forget``: forgetting during Experiment 1's learning trials (the paper: off);
* ``environments``: corridors swapped for ablation corridors (``{"A": "A-unique"}``: every
  trial the protocol runs in A runs in ``experiments/environments/A-unique.toml``), to test an
  explanation by changing only the corridor it blames.

Forgetting "counted per metre" or "per trial" is the paper's recovery equation with its
time constant in metres or trials instead of presentations: one Euler step per 10 cm
presentation of ``tau dy/dt = alpha (y0 - y)`` with ``tau = 100 m`` is the step of
``tau = 100 / 0.1 = 1000`` presentations (and 100 trials of 100 presentations: 10,000).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from habsom import defaults
from habsom.core.place import TOLERANCE_SCANS, PlaceParams
from habsom.core.place_novelty import PLACE_WEIGHT
from habsom.experiments.errors import ExperimentError
from habsom.timebase import presentations_per_unit, to_presentations

__all__ = [
    "ABLATIONS",
    "CANDIDATES",
    "COMBINATIONS",
    "CORRIDOR_ABLATIONS",
    "DEFAULT_VARIANT",
    "MODEL_VARIANTS",
    "PLACE_VARIANTS",
    "VARIANTS",
    "Variant",
    "combine",
    "get",
]

SPACING_M = 0.1  # a scan every 10 cm (the paper)
PRESENTATIONS_PER_METRE = presentations_per_unit("metre", spacing=SPACING_M)
PRESENTATIONS_PER_TRIAL = 10.0 * PRESENTATIONS_PER_METRE  # 10 m trials


@dataclass(frozen=True)
class Variant:
    """A named configuration of the filter for the experiments.

    Parameters
    ----------
    name : str
        Command-line name (``habsom reproduce --variant NAME``).
    title : str
        One line for tables and figures.
    changes : tuple of str
        Each change from the paper, in words, for the report.
    params : mapping, optional
        Keywords of the model (:class:`habsom.NoveltyFilter` for ``"som"``) that differ from
        its defaults.
    radius_schedule : tuple of int, optional
        Radius of the k-th learning trial of a filter's life (the last value holds).
    exp1_forget : bool, default=False
        Forgetting on during Experiment 1's learning trials.
    environments : mapping of str to str, optional
        The protocol's environment name -> the environment that replaces it (a file name, without
        ``.toml``, in ``habsom/experiments/environments/``; see :func:`~habsom.experiments.trials.sim_source`).
    model : str, default="som"
        The novelty model's registry name; the radius schedule applies to a model with a
        neighbourhood radius (:class:`~habsom.core.protocol.Neighbourhood`: the SOM).
    place : str, optional
        A place-aware readout: the model's novelty combined, as
        :func:`habsom.core.place_novelty.combine` names it (``"noisy-or"``, ...), with the
        novelty at this place of a :class:`~habsom.core.place.PlaceMemory` beside the model,
        keyed by the distance along each trial (``None``: the model's readout alone).
    """

    name: str
    title: str
    changes: tuple[str, ...] = ()
    params: Mapping[str, Any] = field(default_factory=dict)
    radius_schedule: tuple[int, ...] | None = None
    exp1_forget: bool = False
    environments: Mapping[str, str] = field(default_factory=dict)
    model: str = defaults.MODEL
    place: str | None = None

    def radius_for(self, learning_trial: int) -> int | None:
        """The radius of the filter's ``learning_trial``-th learning trial (0-based), or None."""
        if not self.radius_schedule:
            return None
        return self.radius_schedule[min(learning_trial, len(self.radius_schedule) - 1)]


def _by_name(*variants: Variant) -> dict[str, Variant]:
    """The variants as a table by name."""
    return {v.name: v for v in variants}


PAPER = Variant("paper", "the paper's exact filter")

#: Candidate variants, each one change from the paper (compared in the report).
CANDIDATES: dict[str, Variant] = _by_name(
    Variant(
        "eta-nb",
        "neighbours learn at eta/5",
        ("neighbour learning rate 0.05 (winner 0.25)",),
        {"eta_neighbour": 0.05},
    ),
    Variant(
        "shrink",
        "neighbourhood shrinks to the winner after the first trial",
        ("radius 1 in a filter's first learning trial, 0 afterwards",),
        radius_schedule=(1, 0),
    ),
    Variant(
        "per-metre",
        "forgetting counted per metre",
        ("tau_recover = 100 metres of travel (1000 presentations at 10 cm)",),
        {"tau_recover": to_presentations(100.0, "metre", spacing=SPACING_M)},
    ),
    Variant(
        "per-trial",
        "forgetting counted per trial",
        ("tau_recover = 100 trials (10,000 presentations)",),
        {"tau_recover": 100.0 * PRESENTATIONS_PER_TRIAL},
    ),
)

#: Ablations of the paper's filter, reported so a reader sees why the defaults are what they are.
ABLATIONS: dict[str, Variant] = _by_name(
    Variant(
        "exp1-forget-on",
        "Experiment 1 with forgetting on",
        ("forgetting on during Experiment 1's learning trials",),
        exp1_forget=True,
    ),
    Variant(
        "s-equals-d",
        "S = d (the paper's literal stimulus)",
        ("stimulus S_j = d_j, the squared distance",),
        {"stimulus": "distance"},
    ),
)


#: The rehearsal explanation tested (docs/reproduction.md): door_2 made unlike the other doors.
UNIQUE_DOOR = Variant(
    "unique-door",
    "door_2 a double door (rehearsal test)",
    ("A and A* replaced by A-unique and A_star-unique: door_2 a 1.80 m double door",),
    environments={"A": "A-unique", "A*": "A_star-unique"},
)


def combine(*parts: Variant) -> Variant:
    """One variant applying the changes of several (their parameters must not conflict)."""
    params: dict[str, Any] = {}
    envs: dict[str, str] = {}
    schedule: tuple[int, ...] | None = None
    models = {v.model for v in parts}
    if len(models) > 1:
        raise ExperimentError(
            f"variants {[p.name for p in parts]} use different models {sorted(models)}"
        )
    for v in parts:
        for table, new in ((params, v.params), (envs, v.environments)):
            for k, x in new.items():
                if k in table and table[k] != x:
                    raise ExperimentError(f"variants {[p.name for p in parts]} disagree on {k}")
                table[k] = x
        schedule = v.radius_schedule or schedule
    return Variant(
        "+".join(v.name for v in parts),
        " and ".join(v.title for v in parts),
        tuple(c for v in parts for c in v.changes),
        params,
        schedule,
        any(v.exp1_forget for v in parts),
        envs,
        models.pop(),
    )


def _combinations() -> dict[str, Variant]:
    """Every combination of two or three of the candidate changes (one forgetting unit)."""
    c = CANDIDATES
    out = {}
    for forgetting in (None, c["per-metre"], c["per-trial"]):
        for nb in (None, c["eta-nb"]):
            for shrink in (None, c["shrink"]):
                parts = [v for v in (nb, shrink, forgetting) if v is not None]
                if len(parts) >= 2:
                    v = combine(*parts)
                    out[v.name] = v
    return out


#: Combinations of the candidates, run so that the report shows none was left untried.
COMBINATIONS: dict[str, Variant] = _combinations()

#: The variant shipped as the recommended one (see docs/reproduction.md for the argument).
DEFAULT_VARIANT = "per-metre"

VARIANTS: dict[str, Variant] = {"paper": PAPER, **CANDIDATES}

#: Other novelty models through the same protocol (each with its own paper's defaults).
MODEL_VARIANTS: dict[str, Variant] = _by_name(
    Variant(
        "gwr",
        "Grow When Required network (Marsland, Shapiro & Nehmzow 2002)",
        (
            "the novelty model is a GWR network with the 2002 paper's defaults (a_T = 0.95, "
            "h_T = 0.1, eps_b = 0.1, eps_n = 0.01, a_max = 50), starting from two nodes; "
            "novelty is the winner's firing counter, forgetting as the SOM's "
            "(tau_recover = 100)",
        ),
        model="gwr",
    ),
)

#: Corridor ablations: the paper's filter and the shipped variant in corridors changed to test
#: an explanation (kept out of the claims tables; the report compares them with the shipped
#: corridors in their own section).
CORRIDOR_ABLATIONS: dict[str, Variant] = _by_name(
    UNIQUE_DOOR, combine(CANDIDATES[DEFAULT_VARIANT], UNIQUE_DOOR)
)


#: Place-aware readouts: run only when asked for (``--variant``), so that a reproduction
#: without them is unchanged.
PLACE_AWARE = Variant(
    "place",
    "the paper's filter read at this place (noisy-or with a place memory)",
    (
        f"novelty = 1 - (1 - s)(1 - {PLACE_WEIGHT:g} p): s the paper's efficacy readout, "
        "p the novelty at this place of a place memory beside the map (a habituating "
        "synapse per place and unit, the paper's dynamics; its readout smoothed over "
        f"{PlaceParams.smooth} scans), keyed by the distance along each 10 m trial, "
        f"places {TOLERANCE_SCANS:g} x the median spacing of the first "
        f"{PlaceParams.calibration} learning scans; the place synapses are "
        "efficacies: the weights reading starts them at rest",
    ),
    place="noisy-or",
)
PLACE_VARIANTS: dict[str, Variant] = {PLACE_AWARE.name: PLACE_AWARE}


def all_variants() -> dict[str, Variant]:
    """Every configuration by name: the paper's, the candidates, ablations, combinations,
    corridor ablations, other models and place-aware readouts (the choices of
    ``habsom reproduce --variant``)."""
    return {
        **VARIANTS,
        **ABLATIONS,
        **COMBINATIONS,
        **CORRIDOR_ABLATIONS,
        **MODEL_VARIANTS,
        **PLACE_VARIANTS,
    }


def get(name: str) -> Variant:
    """The variant (or ablation) called ``name``; ``ValueError`` naming the choices otherwise.

    >>> get("per-metre").params["tau_recover"]
    1000.0
    >>> get("eta-nb+per-metre").changes[0]
    'neighbour learning rate 0.05 (winner 0.25)'
    """
    table = all_variants()
    if name not in table:
        raise ExperimentError(f"unknown variant {name!r}; choose from {', '.join(sorted(table))}")
    return table[name]
