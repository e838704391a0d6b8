"""The paper's experiments end to end: protocol, claims, variants, report and figures.

``habsom reproduce`` (:mod:`habsom.cli.reproduce`) runs :func:`habsom.experiments.runner.reproduce`.
The modules, one job each:

:mod:`~habsom.experiments.trials`
    What one pass of the robot presents (:class:`ScanPass`) and where passes come from.
:mod:`~habsom.experiments.variants`
    The paper's filter, the shipped variant and the ablations, as named configurations.
:mod:`~habsom.experiments.protocol`
    The sequences of trials of Experiments 1 and 2 over one seed.
:mod:`~habsom.experiments.claims`
    The paper's claims as pure functions of novelty and labels, with their thresholds.
:mod:`~habsom.experiments.report`
    ``summary.json`` and ``REPORT.md``.
:mod:`~habsom.viz.experiments` (with the other figures)
    Novelty against distance, one panel per trial, the environment's features above.
:mod:`~habsom.experiments.runner`
    Everything over many seeds, spread over the cores.
"""

from __future__ import annotations

from habsom.experiments.claims import CLAIM_IDS, QUIET, ClaimResult, evaluate
from habsom.experiments.protocol import NoveltyTrace, SeedResult, run_seed
from habsom.experiments.trials import ScanPass, ScanPassSource
from habsom.experiments.variants import ABLATIONS, VARIANTS, Variant

__all__ = [
    "ABLATIONS",
    "CLAIM_IDS",
    "QUIET",
    "VARIANTS",
    "ClaimResult",
    "NoveltyTrace",
    "ScanPass",
    "ScanPassSource",
    "SeedResult",
    "Variant",
    "evaluate",
    "run_seed",
]
