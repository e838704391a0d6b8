"""The detector benchmark: labelled scenarios, detector wrappers, metrics, runner, report.

``habsom benchmark`` runs every detector on every scenario under two protocols
(learn-then-score and streaming) and writes a JSON table, a Markdown report and figures;
see ``docs/benchmark.md``.
"""

from __future__ import annotations

from habsom.evaluation.errors import (
    DetectorUnavailableError,
    EvaluationError,
    ScenarioUnavailableError,
)
from habsom.evaluation.scenarios import (
    SCENARIOS,
    Injection,
    Scenario,
    build_scenario,
    inject_obstacles,
)

__all__ = [
    "SCENARIOS",
    "DetectorUnavailableError",
    "EvaluationError",
    "Injection",
    "Scenario",
    "ScenarioUnavailableError",
    "build_scenario",
    "inject_obstacles",
]
