"""The scoring pipeline: a log (or a stream of scans) in, novelty per presented scan out.

One line of data flow: a reader yields scans, :func:`~habsom.io.prepare.to_inputs` turns
ranges into the model's inputs, the presenter (:class:`~habsom.io.present.Presenter`) picks
(and, by distance, averages) the scans the model sees, the model returns novelty and the
winner, and sinks (:mod:`habsom.sinks`) write it.

- :mod:`~habsom.pipeline.config`: :class:`ScoreConfig`, a run's options in four parts;
- :mod:`~habsom.pipeline.run`: the one scorer loop over blocks (:func:`score_blocks`), a
  whole log (:func:`score_log`), a file into its outputs (:func:`score_file`);
- :mod:`~habsom.pipeline.stream`: scans one at a time (:class:`StreamScorer`,
  :func:`score_stream`), the form live use takes;
- :mod:`~habsom.pipeline.model`: the model a run starts from, its time constants;
- :mod:`~habsom.pipeline.outputs`: outputs checked before and written after a run;
- :mod:`~habsom.pipeline.place`: novelty at this place beside the model's, from the
  odometry (``place``, off by default).

Examples
--------
>>> import numpy as np
>>> from habsom.io import ScanLog
>>> log = ScanLog(np.full((4, 16), 1.0), "ranges")
>>> result = score_log(log, ScoreConfig())
>>> result.novelty.round(3).tolist()
[1.0, 0.7, 0.494, 0.353]
"""

from __future__ import annotations

from habsom.pipeline.config import (
    MAX_RING,
    ModelOptions,
    PresentOptions,
    ScoreConfig,
    WriteOptions,
)
from habsom.pipeline.model import (
    apply_time_base,
    build_model,
    measured_rate,
    measured_spacing,
    stream_model,
)
from habsom.pipeline.outputs import check_outputs, write_outputs
from habsom.pipeline.record import Scored, ScoreResult, ScoreSummary
from habsom.pipeline.run import CHUNK, exact_median, score_blocks, score_file, score_log, streams
from habsom.pipeline.stream import StreamScorer, score_stream

__all__ = [
    "CHUNK",
    "MAX_RING",
    "ModelOptions",
    "PresentOptions",
    "ScoreConfig",
    "ScoreResult",
    "ScoreSummary",
    "Scored",
    "StreamScorer",
    "WriteOptions",
    "apply_time_base",
    "build_model",
    "check_outputs",
    "exact_median",
    "measured_rate",
    "measured_spacing",
    "score_blocks",
    "score_file",
    "score_log",
    "score_stream",
    "stream_model",
    "streams",
    "write_outputs",
]
