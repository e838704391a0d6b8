"""``summary.json`` and ``REPORT.md`` from evaluated claims.

``summary.json`` (its schema)::

    {"variant": "paper", "seeds": N, "elapsed_s": T,
     "claims": [{"id", "claim", "measured", "threshold", "passed", "fraction_of_seeds"}, ...]}

``measured`` maps each quantity of the claim to its median over the seeds (``null`` where it
is not finite, e.g. a wall never quiet); ``passed`` is the claim's test on those medians.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from habsom.experiments.claims import ClaimResult
from habsom.experiments.variants import Variant

__all__ = ["summary", "verdict", "write_report", "write_summary"]

# Fractions of seeds behind the verdicts (fixed in advance).
_MOSTLY = 0.75
_SOME = 0.25


def _num(x: float) -> float | None:
    return round(float(x), 4) if math.isfinite(x) else None


def summary(
    variant: str, seeds: int, elapsed_s: float, claims: Sequence[ClaimResult]
) -> dict[str, Any]:
    """The ``summary.json`` object."""
    return {
        "variant": variant,
        "seeds": int(seeds),
        "elapsed_s": round(float(elapsed_s), 2),
        "claims": [
            {
                "id": c.id,
                "claim": c.claim,
                "measured": {k: _num(v) for k, v in c.measured.items()},
                "threshold": c.threshold,
                "passed": bool(c.passed),
                "fraction_of_seeds": round(c.fraction_of_seeds, 4),
            }
            for c in claims
        ],
    }


def write_summary(path: str | os.PathLike[str], obj: Mapping[str, Any]) -> None:
    """Write a summary object as indented JSON (strict: no NaN)."""
    from habsom._atomic import atomic_path

    text = json.dumps(obj, indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def verdict(c: ClaimResult) -> str:
    """The verdict on a claim: reproduced, partly or not reproduced.

    reproduced: holds for the median seed and on at least 75% of seeds; partly: holds for the
    median but on fewer seeds, or fails for the median but holds on at least 25% of seeds.
    """
    if c.passed and c.fraction_of_seeds >= _MOSTLY:
        return "reproduced"
    if c.passed or c.fraction_of_seeds >= _SOME:
        return "partly"
    return "not reproduced"


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return "never" if x > 0 else "n/a"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _measured(c: ClaimResult, keys: Sequence[str] | None = None) -> str:
    parts = []
    for k in keys or list(c.measured):
        _, q1, q3, _ = c.spread[k]
        parts.append(f"{k} {_fmt(c.measured[k])} [{_fmt(q1)}, {_fmt(q3)}]")
    return "; ".join(parts)


def _why(c: ClaimResult) -> str:
    """Which part of the test held or failed, in numbers (from the medians)."""
    m = c.measured
    cid = c.id.split(":")[0]
    if cid == "fig1-recovery":
        return f"{_fmt(m['presentations'])} presentations to 95% of y0"
    if cid == "e1-learns-a":
        return (
            f"mean N1 {_fmt(m['mean_N1'])} vs N3 {_fmt(m['mean_Nlast'])}; N3 quiet in "
            f"{m['quiet_Nlast']:.0%} of scans (need 90%)"
        )
    if cid == "e1-wall-fast":
        return (
            f"plain wall first quiet at {_fmt(m['first_quiet_m'])} m (need <= 2 m); median "
            f"after {_fmt(m['median_after'])} (need < 0.2)"
        )
    if cid == "e1-b-doors":
        return (
            f"doors/plain {_fmt(m['ratio'])}x by mean, {_fmt(m['ratio_peak'])}x by peak (need "
            f"2x); plain wall quiet in {m['plain_quiet']:.0%} (need 90%)"
        )
    if cid == "e1-control":
        return f"B after control / B after A = {_fmt(m['ratio'])}x (need 2x)"
    line = (
        f"mean {_fmt(m['first'])} -> {_fmt(m['last'])} ({m['change']:+.3f}); peak "
        f"{_fmt(m['peak_first'])} -> {_fmt(m['peak_last'])} ({m['peak_change']:+.3f})"
    )
    if "plain_quiet_min" in m:
        line += f"; plain wall quiet in >= {m['plain_quiet_min']:.0%} of every A trial"
    return line


#: Efficacy below which a unit counts as habituated, as in the evidence (y < 0.5).
_HABITUATED = 0.5
#: A share of scans above which a rehearsal is "most" of them.
_MOST = 0.5


def _exp2_notes(
    e: Mapping[str, float], *, units: int, tau_recover: float, scans_per_trial: float
) -> list[str]:
    """The measured reasons behind Experiment 2, with the paper's filter (numbers of this run).

    Every sentence that states a conclusion is chosen by the numbers it rests on.
    """
    habituated = e["open_door_winner_y"] < _HABITUATED
    forgot = e["open_door_first_L3"] >= e["open_door_first_L1"]
    door_rehearsed = e["closed_door_shared"] > _MOST
    a_rehearsed = e["a_features_shared"] > _MOST
    works = (
        e["closed_door_rise_unrehearsed"] > e["closed_door_rise_rehearsed"]
        and e["a_features_rise_unrehearsed"] > e["a_features_rise_rehearsed"]
    )
    return [
        "## What the evidence says about Experiment 2 (the paper's filter, this run)",
        "",
        "- *Weights reading*: every efficacy starts at y0, so the first A trial (N0) is novel "
        "everywhere (see the `_exp2_weights` figures) and nothing habituated is there to be "
        "forgotten; learning in A* or B habituates the units A shares with them.",
        f"- *Whole state*: Experiment 1 (forgetting off) leaves {_fmt(e['habituated_units'])} "
        f"of {units} units habituated (y < {_HABITUATED:g}): winners and their neighbours, which "
        "learn at the winner's rate (neighbour / all-pairs weight distance "
        f"{_fmt(e['neighbour_ratio'])}). The open door's scans in A* L1 are won by "
        f"{_fmt(e['open_door_units'])} distinct units"
        + (
            f", already habituated: their mean novelty is {_fmt(e['open_door_winner_y'])}, so "
            "the open door is not initially novel."
            if habituated
            else f"; their mean novelty is {_fmt(e['open_door_winner_y'])}, so the open door "
            "is initially novel."
        ),
        "- *Forgetting between passes*: a winning unit wins a median of "
        f"{_fmt(e['wins_per_unit_exp2a'])} times per A* trial; the open door's first scan reads "
        f"{_fmt(e['open_door_first_L1'])} in L1 and {_fmt(e['open_door_first_L3'])} in L3: with "
        f"tau_recover = {tau_recover:g} presentations what is learned in one "
        f"{scans_per_trial:g}-scan pass is "
        + ("largely forgotten before the next." if forgot else "partly kept to the next."),
        f"- *The closed door*: {_fmt(100 * e['closed_door_shared'])}% of its own scans in N1 are "
        "won by units that also won in the A* trial before"
        + (
            ": A*'s other doors are closed and look alike to the sonars, so learning in A* "
            "rehearses the closed door."
            if door_rehearsed
            else ", fewer than half: learning in A* rehearses only part of the closed door."
        ),
        f"- *A's features*: {_fmt(100 * e['a_features_shared'])}% of their own scans in N1 of "
        "Experiment 2b are won by units that also won in the B trial before: learning B "
        + ("rehearses them." if a_rehearsed else "rehearses fewer than half of them."),
        (
            "- *Forgetting does work where nothing rehearses*"
            if works
            else "- *Forgetting is not clearly stronger where nothing rehearses*"
        )
        + ": from N1 to N3 the closed door's scans "
        "whose units A* learning never uses change by "
        f"{e['closed_door_rise_unrehearsed']:+.3f} (the rehearsed ones by "
        f"{e['closed_door_rise_rehearsed']:+.3f}); A's features whose units B learning never "
        f"uses change by {e['a_features_rise_unrehearsed']:+.3f} (rehearsed: "
        f"{e['a_features_rise_rehearsed']:+.3f}).",
    ]


#: ``(shipped, ablation)`` configuration pairs, every configuration's claims, and per
#: configuration the median rehearsal shares (``reach0``: won by an A* L1 winner; ``reach1``:
#: by a unit within one grid step of one).
RehearsalTest = tuple[
    Sequence[tuple[str, str]],
    Mapping[str, Sequence[ClaimResult]],
    Mapping[str, Mapping[str, float]],
]

_REHEARSAL_CLAIMS = ("e2-door-learned", "e2-door-forgotten")


def _cell(c: ClaimResult) -> str:
    m = c.measured
    extra = f", wall quiet >= {m['plain_quiet_min']:.0%}" if "plain_quiet_min" in m else ""
    return f"{'✔' if c.passed else '✘'} {m['change']:+.3f}{extra} ({c.fraction_of_seeds:.0%})"


def _rehearsal_section(test: RehearsalTest) -> list[str]:
    """ "Testing the rehearsal explanation": shipped corridors against the unique-door ones."""
    pairs, claims, shares = test
    by = {n: {c.id: c for c in claims[n]} for pair in pairs for n in pair}
    lines = [
        "## Testing the rehearsal explanation",
        "",
        "The explanation above says the closed door cannot be forgotten because learning in A* "
        "rehearses it: door_2 looks like A*'s other, closed doors. The test changes only that: "
        "configuration `unique-door` runs every trial in A and A* (Experiment 1 included, so the "
        "starting state is consistent) in `A-unique` / `A_star-unique` "
        "(`src/habsom/experiments/environments/`), where door_2 is a 1.80 m double door instead "
        "of a 0.91 m door, and nothing else differs; same seeds, same thresholds. Prediction: "
        "less rehearsal, and the closed door's response rises (`e2-door-forgotten` passes). "
        "Cells: ✔/✘ for the median seed, the median change (L1 -> L3 at the open door; N1 -> N3 at "
        "the closed door, with the plain-wall condition), then the fraction of seeds passing.",
        "",
        "| claim | reading | filter | shipped corridor | unique-door corridor |",
        "|---|---|---|---|---|",
    ]
    held = []
    for cid in _REHEARSAL_CLAIMS:
        for reading in ("weights", "state"):
            for shipped, ablation in pairs:
                a, b = by[shipped][f"{cid}:{reading}"], by[ablation][f"{cid}:{reading}"]
                lines.append(f"| `{cid}` | `{reading}` | `{shipped}` | {_cell(a)} | {_cell(b)} |")
                if cid == "e2-door-forgotten" and b.passed and not a.passed:
                    held.append(f"`{shipped}` `{reading}`")
    for k, what in (
        ("reach0", "won by a unit that also won in A* L1"),
        ("reach1", "won by such a unit or one of its grid neighbours"),
    ):
        rows = {(_fmt(shares[s][k]), _fmt(shares[a][k])): s for s, a in pairs}
        for (x, y), shipped in rows.items():  # winners do not depend on forgetting: one row
            who = f"`{shipped}`" if len(rows) > 1 else "every filter"
            lines.append(
                f"| rehearsal: share of the closed door's own N1 scans {what} | `state` | "
                f"{who} | {x} | {y} |"
            )
    s, u = shares[pairs[0][0]], shares[pairs[0][1]]
    distinct = u["reach0"] < s["reach0"]
    covered = u["reach1"] > _MOST
    verdict_line = (
        "**The prediction held** for " + ", ".join(held) + "."
        if held
        else "**The prediction did not hold**: `e2-door-forgotten` passes in the unique-door "
        "corridor for no filter and no reading."
    )
    lines += [
        "",
        f"{verdict_line} "
        + (
            "The double door does make door_2 perceptually distinct: the share"
            if distinct
            else "The double door does not make door_2 more distinct to the map: the share"
        )
        + " of the closed door's own scans won by a unit A* learning also wins goes from "
        f"{_fmt(100 * s['reach0'])}% to {_fmt(100 * u['reach0'])}%. The map's neighbours learn "
        f"at the winner's rate (radius 1), and {_fmt(100 * u['reach1'])}% of those scans "
        f"(shipped: {_fmt(100 * s['reach1'])}%) are won by an A* winner or one of its grid "
        "neighbours"
        + (
            ", so A* learning keeps rehearsing most of the closed door through the neighbourhood."
            if covered
            else ", so the neighbourhood rehearses less than half of the closed door."
        )
        + " "
        + (
            "The rehearsal argument is supported in its narrow form: a distinct door is forgotten."
            if held
            else "The rehearsal argument stands only in its wider form (A* learning, winners "
            "and neighbours, touches most units the closed door uses); a door that differs "
            "more, or a map whose neighbours learn less, would be the next test."
            if covered
            else "Neither form of the rehearsal argument explains this run: the closed door is "
            "neither forgotten nor mostly rehearsed."
        ),
    ]
    return lines


def _paper_sizes(v: Variant) -> dict[str, Any]:
    """The map size, forgetting constant and trial length behind Experiment 2's sentences."""
    import inspect

    from habsom.experiments.variants import PRESENTATIONS_PER_TRIAL
    from habsom.models.som import FilterParams, NoveltyFilter

    sig = inspect.signature(NoveltyFilter.__init__).parameters
    rows = int(v.params.get("rows", sig["rows"].default))
    cols = int(v.params.get("cols", sig["cols"].default))
    tau = float(v.params.get("tau_recover", FilterParams().tau_recover))
    return {"units": rows * cols, "tau_recover": tau, "scans_per_trial": PRESENTATIONS_PER_TRIAL}


def _claims_table(claims: Sequence[ClaimResult]) -> list[str]:
    rows = [
        "| id | the paper's claim | test (threshold) | median [IQR] of what is measured | seeds passing | verdict | why |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        rows.append(
            f"| `{c.id}` | {c.claim} | {c.threshold} | {_measured(c)} | "
            f"{c.fraction_of_seeds:.0%} | **{verdict(c)}** | {_why(c)} |"
        )
    return rows


def _mark(c: ClaimResult) -> str:
    return f"{'✔' if c.passed else '✘'} {c.fraction_of_seeds:.0%}"


def _header(first: str, names: Iterable[str]) -> list[str]:
    """A Markdown table's header: ``first``, then one column per configuration name.

    >>> _header("claim", ["paper", "per-metre"])
    ['| claim | `paper` | `per-metre` |', '|---|---|---|']
    """
    cols = [f"`{n}`" for n in names]
    return [f"| {first} | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]


def _configurations_section(
    ids: Sequence[str],
    results: Mapping[str, Sequence[ClaimResult]],
    configs: Mapping[str, Variant],
) -> list[str]:
    """The rows of "Every configuration" below its header, and the list of configurations."""
    lines: list[str] = []
    by = {n: {c.id: c for c in cs} for n, cs in results.items()}
    for cid in ids:
        lines.append(f"| `{cid}` | " + " | ".join(_mark(by[n][cid]) for n in results) + " |")
    lines.append(
        "| **passing** | "
        + " | ".join(f"**{sum(c.passed for c in cs)}**" for cs in results.values())
        + " |"
    )
    lines += ["", "Configurations:", ""]
    for n in results:
        v = configs[n]
        ch = "; ".join(v.changes) if v.changes else "none (the paper's filter)"
        lines.append(f"- `{n}`: {v.title}. Changes: {ch}.")
    return lines


def _combinations_section(
    ids: Sequence[str], combinations: Mapping[str, Sequence[ClaimResult]]
) -> list[str]:
    """The section on every combination of the candidate changes: claims holding by group."""
    lines: list[str] = []
    n_e1 = sum(not i.startswith("e2") for i in ids)
    n_w = sum(i.endswith(":weights") for i in ids)
    n_st = sum(i.endswith(":state") for i in ids)
    lines += [
        "",
        "## Every combination of the candidate changes",
        "",
        "Claims holding for the median seed, by group; then the claims that fail.",
        "",
        f"| configuration | all (of {len(ids)}) | Figure 1 + Exp. 1 (of {n_e1}) | "
        f"Exp. 2 `:weights` (of {n_w}) | Exp. 2 `:state` (of {n_st}) | failing |",
        "|---|---|---|---|---|---|",
    ]
    for n, cs in combinations.items():
        e1 = sum(c.passed for c in cs if not c.id.startswith("e2"))
        w = sum(c.passed for c in cs if c.id.endswith(":weights"))
        st = sum(c.passed for c in cs if c.id.endswith(":state"))
        fails = ", ".join(f"`{c.id}`" for c in cs if not c.passed)
        lines.append(f"| `{n}` | {e1 + w + st} | {e1} | {w} | {st} | {fails} |")
    return lines


def write_report(
    path: str | os.PathLike[str],
    *,
    command: str,
    main: Variant,
    seeds: int,
    elapsed_s: float,
    results: Mapping[str, Sequence[ClaimResult]],
    combinations: Mapping[str, Sequence[ClaimResult]],
    configs: Mapping[str, Variant],
    evidence: Mapping[str, Mapping[str, float]],
    evidence_meaning: Mapping[str, str],
    figures: Sequence[str],
    rehearsal_test: RehearsalTest | None = None,
    extra: Sequence[Sequence[str]] = (),
) -> None:
    """Write ``REPORT.md``: the main variant's claims, the comparison, evidence, figures.

    ``results`` maps configuration names (``main.name`` among them) to their evaluated claims;
    ``evidence`` maps configuration names to median evidence quantities; ``rehearsal_test``
    adds the section comparing the shipped corridors with the unique-door ones; ``extra``
    sections (lists of lines) come after it.
    """
    claims = results[main.name]
    n_ok = sum(c.passed for c in claims)
    lines = [
        "# Reproduction of Marsland, Nehmzow & Shapiro (2000)",
        "",
        f"Made by `{command}` ({seeds} seeds, {elapsed_s:.1f} s). Variant **{main.name}**: "
        f"{main.title}."
        + ("" if not main.changes else " Changes from the paper: " + "; ".join(main.changes) + "."),
        "",
        "Each seed draws new initial weights, new start offsets and new sensor noise. A claim "
        "*passes* when its test holds for the median seed (the median of each measured quantity "
        "over the seeds); *seeds passing* is the fraction of seeds on which it holds alone. "
        "Verdicts: **reproduced** = passes and holds on >= 75% of seeds; **partly** = passes on "
        "fewer seeds, or fails for the median but holds on >= 25%; otherwise **not reproduced**. "
        "Spread: [25th, 75th percentile] over seeds. Experiment 2 is run under both readings of "
        '"the network weights learned when exploring environment A were used": `:weights` '
        "(weights only, every efficacy back at y0) and `:state` (the whole state).",
        "",
        f"**{n_ok} of {len(claims)} claims pass for the median seed.**",
        "",
        "## Claims",
        "",
        *_claims_table(claims),
        "",
        "## Every configuration",
        "",
        "✔/✘: the claim holds / fails for the median seed; the percentage: seeds passing.",
        "",
        *_header("claim", results),
    ]
    ids = [c.id for c in claims]
    lines += _configurations_section(ids, results, configs)
    lines += _combinations_section(ids, combinations)
    lines += [
        "",
        "## Evidence for the reference study's findings",
        "",
        "Medians over seeds.",
        "",
        *_header("quantity", evidence),
    ]
    for k, meaning in evidence_meaning.items():
        lines.append(f"| {meaning} | " + " | ".join(_fmt(evidence[n][k]) for n in evidence) + " |")
    if "paper" in evidence:
        lines += ["", *_exp2_notes(evidence["paper"], **_paper_sizes(configs.get("paper", main)))]
    if rehearsal_test is not None:
        lines += ["", *_rehearsal_section(rehearsal_test)]
    for section in extra:
        lines += ["", *section]
    lines += ["", "## Figures", ""]
    lines += [f"- [`{f}`]({f})" for f in figures]
    lines += [
        "",
        "The argument (what fails, why, which variant and why that one) is in "
        "`docs/reproduction.md`.",
        "",
    ]
    from habsom._atomic import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines))
