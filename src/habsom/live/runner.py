"""The live loop: a source's messages through the scorer to the sinks, the state kept safe.

Sources: :class:`ReplaySource` (a log, paced at its recorded rate times ``speed``, or as
fast as possible) and :class:`TransportSource` (ROS 2 topics over DDS or Zenoh, through
:mod:`habsom.transports`). :class:`StateKeeper` saves the model atomically every
``every_s`` seconds and when the loop ends, so a crash loses at most one period of
learning. :func:`run` is the loop; :class:`LiveStats` what it measured (latency from a
message's receipt to its novelty's publication included).
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

import numpy as np

from habsom import defaults
from habsom.errors import ParameterError
from habsom.io.stream import Scan, ScanStream
from habsom.live.messages import LASER, ODOMETRY, RANGE
from habsom.live.scorer import LiveResult, LiveScorer
from habsom.sinks.base import Block, Schema, Sink

if TYPE_CHECKING:
    from habsom.core.place import PlaceMemory
    from habsom.core.protocol import NoveltyModel
    from habsom.transports.base import Message, Transport

__all__ = [
    "LiveStats",
    "ReplaySource",
    "StateKeeper",
    "TransportSource",
    "run",
    "stop_on_signals",
    "warm_up",
]

logger = logging.getLogger("habsom.live")
#: What a live result holds: a time (0 where a source has no clock), no path length column.
_SCHEMA = Schema(has_time=True, has_distance=False)


#: The longest a replay waits between two scans (s, after ``speed``): a longer pause of the
#: log, or a jump of a wrapped clock, is cut to it.
MAX_PAUSE_S = 5.0


class ReplaySource:
    """A log's scans, released at their recorded pace times ``speed``.

    Parameters
    ----------
    stream : ScanStream
        From :func:`habsom.io.stream.iter_scans`.
    speed : float, optional
        1: real time; 2: twice as fast; ``None``: as fast as possible. A log without
        times is replayed as fast as possible; a step back in time goes at once, a pause
        longer than :data:`MAX_PAUSE_S` (a wrapped clock's jump) is cut to it.
    clock, sleep : callables
        ``time.monotonic`` and ``time.sleep``, replaceable in tests.
    """

    def __init__(
        self,
        stream: ScanStream,
        *,
        speed: float | None = 1.0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if speed is not None and not speed > 0:
            raise ParameterError(f"speed={speed}: a positive factor")
        self.stream = stream
        self.speed = speed
        self.clock = clock
        self.sleep = sleep
        self.exhausted = False
        self.dropped = 0
        self.malformed = 0
        self._it: Iterator[Scan] = iter(stream)
        self._t0: tuple[float, int] | None = None
        self._next: Scan | None = None  # a scan whose time has not come yet

    def receive(self, timeout: float) -> list[Scan]:
        """The next scan, once its time has come (waiting at most ``timeout`` s for it)."""
        if self.exhausted:
            return []
        scan = self._next or next(self._it, None)
        self._next = None
        if scan is None:
            self.exhausted = True
            return []
        if self.speed is not None and scan.stamp_ns is not None:
            now = self.clock()
            if self._t0 is None:
                self._t0 = (now, scan.stamp_ns)
            last_due, last_ns = self._t0  # the scan released last
            # a step back goes at once, a pause (a wrapped clock, say) at most MAX_PAUSE_S
            step = min(max((scan.stamp_ns - last_ns) / 1e9 / self.speed, 0.0), MAX_PAUSE_S)
            due = last_due + step
            if due - now > timeout:
                self.sleep(timeout)
                self._next = scan
                return []
            if due > now:
                self.sleep(due - now)
            self._t0 = (due, scan.stamp_ns)
        return [scan]

    def close(self) -> None:
        """Release the log."""
        self.stream.close()


class TransportSource:
    """Scan and odometry topics subscribed on a transport (DDS or Zenoh)."""

    def __init__(
        self,
        transport: Transport,
        *,
        scan_topics: Sequence[str],
        scan_type: str = LASER,
        odom_topic: str | None = None,
    ) -> None:
        if scan_type not in (LASER, RANGE):
            raise ParameterError(f"scan type {scan_type!r}: {LASER} or {RANGE}")
        self.transport = transport
        self.exhausted = False
        for topic in scan_topics:
            transport.subscribe(topic, scan_type)
        if odom_topic:
            transport.subscribe(odom_topic, ODOMETRY)

    def receive(self, timeout: float) -> list[Message]:
        """The messages waiting (oldest first), waiting at most ``timeout`` s for one."""
        return self.transport.receive(timeout)

    @property
    def dropped(self) -> int:
        """Messages the transport dropped because the loop fell behind."""
        return int(self.transport.dropped)

    @property
    def malformed(self) -> int:
        """Payloads that did not decode as their type (counted, logged, skipped)."""
        return int(getattr(self.transport, "malformed", 0))

    def close(self) -> None:
        """Close the transport."""
        self.transport.close()


class StateKeeper:
    """Save a model atomically every ``every_s`` seconds, and on demand.

    Parameters
    ----------
    path : path, optional
        The state file (``None``: keep nothing).
    every_s : float, default=30
        Seconds between saves; a crash loses at most this much learning.
    """

    def __init__(
        self,
        path: str | os.PathLike[str] | None,
        *,
        every_s: float = 30.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not every_s > 0:
            raise ParameterError(f"every_s={every_s}: a positive number of seconds")
        self.path = None if path is None else Path(path)
        self.every_s = every_s
        self.clock = clock
        self.saves = 0
        self._last = clock()
        self._saved_n: tuple[int, int] | None = None

    def due(self) -> bool:
        """Whether a period has passed since the last save."""
        return self.clock() - self._last >= self.every_s

    def maybe_save(self, model: NoveltyModel | None) -> bool:
        """Save if a period has passed since the last save; whether it saved."""
        if not self.due():
            return False
        return self.save(model)

    def save(self, model: NoveltyModel | None, place: PlaceMemory | None = None) -> bool:
        """Save now (when there is a model that learned since the last save), with its
        place memory where the run has one."""
        from habsom.pipeline.place import save_model

        self._last = self.clock()
        # what it learned, and what still waits to be learned (a delayed model's queue)
        mark = None if model is None else (model.n_learned, getattr(model, "n_pending", 0))
        if self.path is None or model is None or mark == self._saved_n:
            return False
        save_model(self.path, model, place)
        self._saved_n = mark
        self.saves += 1
        return True


@dataclass
class LiveStats:
    """What a run measured.

    Attributes
    ----------
    results : int
        Results published.
    latency_ns : deque of int
        The latest (up to 100,000) times from a message's receipt to the end of its
        result's publication (ns).
    wall_s : float
        Duration of the run.
    """

    results: int = 0
    latency_ns: deque[int] = field(default_factory=lambda: deque(maxlen=100_000))
    wall_s: float = 0.0

    def latency_ms(self) -> dict[str, float]:
        """Median, 99th percentile and maximum latency (ms), empty before any result."""
        if not self.latency_ns:
            return {}
        a = np.array(self.latency_ns, dtype=np.float64) / 1e6
        return {
            "median": float(np.median(a)),
            "p99": float(np.percentile(a, 99)),
            "max": float(a.max()),
        }


def warm_up(model: str = defaults.MODEL, dim: int = defaults.SECTORS) -> None:
    """Compile the model's kernels for scans of ``dim`` inputs now (numba compiles each
    length's kernels, a second or more), not on the first scan."""
    from habsom.models.registry import make_model

    m = make_model(model, dim, seed=0)
    for _ in range(3):
        m.step(np.zeros(dim))
    m.step(np.zeros(dim), learn=False)


def stop_on_signals() -> threading.Event:
    """An event set by SIGINT (Ctrl-C) or SIGTERM, so that the loop ends and saves."""
    stop = threading.Event()

    def handler(signum: int, _frame: FrameType | None) -> None:
        logger.info("signal %d: stopping", signum)
        stop.set()

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, handler)
        signal.signal(signal.SIGTERM, handler)
    return stop


def run(
    source: ReplaySource | TransportSource,
    scorer: LiveScorer,
    *,
    sinks: Sequence[Sink] = (),
    keeper: StateKeeper | None = None,
    stop: threading.Event | None = None,
    max_results: int | None = None,
    duration_s: float | None = None,
    on_result: Callable[[LiveResult], None] | None = None,
    poll_s: float = 0.1,
) -> LiveStats:
    """Run until the source ends, ``stop`` is set, or a limit is reached; save; return stats.

    Every sink (:mod:`habsom.sinks`) sees every input (``observe``) and takes every result
    as a block of one. Each period of ``keeper`` the state is saved and every sink that
    keeps a file is checkpointed (its ``checkpoint()``: the target replaced by what it has
    so far), so a killed run leaves outputs that match its last save. However the loop ends
    the state is saved; the sinks are closed with the model, or aborted when the loop
    failed (a file output then keeps its target as it was, where it had no result yet).
    """
    stats = LiveStats()
    t0 = time.monotonic()
    stop = stop or threading.Event()
    failed = True
    try:
        for sink in sinks:
            sink.open(replace(_SCHEMA, has_place=scorer.config.places.place != "off"))
        while not stop.is_set():
            for item in source.receive(poll_s):
                for sink in sinks:
                    sink.observe(item)
                if isinstance(item, Scan):
                    result = scorer.feed_scan(item, recv_ns=time.monotonic_ns())
                else:
                    result = scorer.feed(item)
                if result is None:
                    continue
                block = Block.of(result)
                for sink in sinks:
                    sink.write(block)
                if result.recv_ns is not None:
                    stats.latency_ns.append(time.monotonic_ns() - result.recv_ns)
                stats.results += 1
                if on_result is not None:
                    on_result(result)
                if max_results is not None and stats.results >= max_results:
                    stop.set()
                    break
            if keeper is not None and keeper.due():
                keeper.save(scorer.model, scorer.place_memory)
                _checkpoint(sinks)
            if source.exhausted:
                break
            if duration_s is not None and time.monotonic() - t0 >= duration_s:
                break
        failed = False
    finally:
        stats.wall_s = time.monotonic() - t0
        try:
            if keeper is not None:
                keeper.save(scorer.model, scorer.place_memory)
        finally:
            for sink in sinks:
                if failed:
                    sink.abort()
                else:
                    sink.close(scorer.model)
    return stats


def _checkpoint(sinks: Sequence[Sink]) -> None:
    """Replace each file output's target by what it has so far (sinks without a file have no
    ``checkpoint``)."""
    for sink in sinks:
        checkpoint = getattr(sink, "checkpoint", None)
        if checkpoint is not None:
            checkpoint()
