"""Defaults shared across layers, each declared once here.

A model's own hyper-parameters are declared with the model (its parameters table); what
is here is what readers, the pipeline, the live runtime, the views and the CLI agree on.
"""

from __future__ import annotations

__all__ = [
    "DISTRO",
    "FOXGLOVE_PORT",
    "MAX_RANGE",
    "MODEL",
    "PRESET",
    "PRESETS",
    "SECTORS",
    "THRESHOLD",
    "VIEW_PORT",
]

#: Sectors a planar scan (LaserScan, CARMEN, laser CSV) is reduced to: the paper's 16 sonars.
SECTORS = 16
#: Range threshold in metres: readings beyond it count as "nothing near" (the paper's ~4 m).
MAX_RANGE = 4.0
#: Novelty from which a scan is flagged novel.
THRESHOLD = 0.5
#: ROS 2 distribution whose type hashes the live transports and topic writers use.
DISTRO = "jazzy"
#: The model a fresh run builds: the paper's habituating SOM.
MODEL = "som"
#: Named configurations of a fresh run (``--preset``): the model, its readout and the novelty
#: from which a scan is novel. ``paper`` is the paper's filter (the winner's efficacy), what
#: every command does unless told otherwise; ``detect`` is the single configuration that did
#: best over every scenario and protocol of ``habsom benchmark`` (the highest median AUROC of
#: habsom's detectors, chosen once for all of them, no setting per scenario): a GWR read by
#: the range readout, novel from 0.75, where the larger side's mean scaled residual is three
#: times its typical (median) size (the readout is ``a / (1 + a)``). A preset may also set
#: ``delay`` and ``delay_form`` (``--delay``, ``--delay-form``); neither does: no delayed
#: learning moved the streaming median of ``habsom benchmark`` (docs/streaming.md).
PRESETS: dict[str, dict[str, str | float]] = {
    "paper": {"model": MODEL, "novelty": "efficacy", "threshold": THRESHOLD},
    "detect": {"model": "gwr", "novelty": "range", "threshold": 0.75},
}
#: The preset of a run that names none.
PRESET = "paper"
#: Port of the Foxglove WebSocket server (Foxglove's own default).
FOXGLOVE_PORT = 8765
#: Port of the browser view.
VIEW_PORT = 8050
