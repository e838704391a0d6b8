"""The event headline: ranked by events found at the budget, drift above it not rewarded."""

from __future__ import annotations

from habsom.evaluation.detectors import DEFAULT_DETECTOR
from habsom.evaluation.report import Summary, event_verdicts, events_table, over_budget
from habsom.evaluation.runner import Benchmark


def _summary(det: str, family: str, found: float, delay: float, fa: float, n_fa: float) -> Summary:
    return Summary(
        detector=det,
        family=family,
        scenario="object",
        protocol="streaming",
        seeds=1,
        auroc=0.9,
        auroc_min=0.9,
        auroc_max=0.9,
        auprc=0.5,
        detected=found,
        delay=delay,
        false_alarms_per_10m=fa,
        false_alarm_rate=0.01,
        throughput=1e4,
        memory_kib=None,
        stream_mode="online",
        budget_detected=found,
        budget_found=found * 4,
        budget_delay=delay,
        budget_false_alarms=fa,
        budget_false_alarm_count=n_fa,
    )


def _bench(detectors: list[str]) -> Benchmark:
    return Benchmark(
        schema_version=2,
        command="habsom benchmark",
        habsom_version="0",
        machine={},
        seeds=1,
        quick=True,
        quantile=0.99,
        budget_s=3.0,
        detectors=detectors,
        scenarios=["object"],
        protocols=["streaming"],
        elapsed_s=0.0,
        cpu_s=0.0,
        rows=[],
    )


def test_events_rank_found_then_delay_and_drift_counts_as_not_found() -> None:
    rows = [
        _summary(DEFAULT_DETECTOR, "habsom", 0.75, 3.0, 0.5, 1),
        _summary("KNN", "pyod", 0.75, 1.0, 0.0, 0),
        _summary("HalfSpaceTrees", "river", 1.0, 0.0, 40.0, 12),  # alarms everywhere
        _summary("ECOD", "pyod", 0.5, 0.0, 3.0, 1),  # one alarm on a short route: not drift
    ]
    assert over_budget(rows[2]) and not over_budget(rows[3]) and not over_budget(rows[0])
    table = events_table(rows, _bench([r.detector for r in rows]))
    order = [line.split("|")[1].strip() for line in table.splitlines()[2:]]
    assert order == ["KNN", f"**{DEFAULT_DETECTOR}** (habsom default)", "ECOD", "HalfSpaceTrees"]
    assert "over: 40.0" in table and "**75% (1)**" in table
    text, verdicts = event_verdicts(rows, _bench([r.detector for r in rows]))
    # The best peer is KNN (HalfSpaceTrees' 100% is drift): the default finds as many.
    assert "| object | streaming | 75% (3) | KNN | 75% (1) | yes |" in verdicts
    assert "on 1 of 1 scenario-protocol pairs" in text
