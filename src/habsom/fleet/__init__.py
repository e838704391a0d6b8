"""Many logs at once: score a fleet's logs on any executor or a Dask cluster, and report
where the robots met something new.

:func:`score_many` writes one result per log and an index (:class:`FleetIndex`);
:func:`write_report` finds the most novel segments across the fleet.
"""

from habsom.fleet.cluster import local_client
from habsom.fleet.index import FleetError, FleetIndex, LogEntry, read_index
from habsom.fleet.run import FleetRun, expand_paths, score_many, score_one

__all__ = [
    "FleetError",
    "FleetIndex",
    "FleetRun",
    "LogEntry",
    "expand_paths",
    "local_client",
    "read_index",
    "score_many",
    "score_one",
]
