"""Defaults shared across layers, each declared once here.

A model's own hyper-parameters are declared with the model (its parameters table); what
is here is what readers, the pipeline, the live runtime, the views and the CLI agree on.
"""

from __future__ import annotations

__all__ = ["DISTRO", "FOXGLOVE_PORT", "MAX_RANGE", "MODEL", "SECTORS", "THRESHOLD", "VIEW_PORT"]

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
#: Port of the Foxglove WebSocket server (Foxglove's own default).
FOXGLOVE_PORT = 8765
#: Port of the browser view.
VIEW_PORT = 8050
