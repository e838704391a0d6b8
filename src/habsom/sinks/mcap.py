"""MCAP out: the file of ``habsom score --out x.mcap`` (:class:`McapSink`, written whole at
the end, atomically) and the recording of ``habsom live --record x.mcap``
(:class:`McapRecorder`: what came in and what went out, as it comes, into a temporary file
renamed over the target when the run ends). Both write the channels of
:data:`habsom.io.mcap_out.CHANNELS`, encoded alike."""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from habsom import defaults
from habsom.io.mcap_out import CHANNELS, EFFICACY_TOPIC, Record, efficacy_image, result_records
from habsom.sinks.base import Block, Schema, SinkBase

if TYPE_CHECKING:
    from habsom.core.protocol import NoveltyModel
    from habsom.io.stream import ScanStream
    from habsom.pipeline.record import Scored
    from habsom.sinks import SinkContext

__all__ = ["McapRecorder", "McapSink", "live_records", "make"]


def _store(distro: str = defaults.DISTRO) -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(getattr(Stores, f"ROS2_{distro.upper()}"))


class McapSink(SinkBase):
    """A run's results as one MCAP file, written at :meth:`close` with the map's efficacies.

    Parameters
    ----------
    path : path-like
    copy : path-like, optional
        A bag or MCAP whose own messages are copied beside the results.
    report : callable, optional
        Told what had to be assumed (a log without times).
    scans : callable, optional
        Opens the log's scans again (a :class:`~habsom.io.stream.ScanStream`), for
        ``/scan`` at their measured bearings (:func:`habsom.io.mcap_out.scan_message`);
        ignored with ``copy``, whose messages hold the scans as recorded.
    max_range : float, default=4.0
        ``range_max`` of that ``/scan``.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        copy: str | os.PathLike[str] | None = None,
        report: Any = None,
        scans: Callable[[], ScanStream] | None = None,
        max_range: float = defaults.MAX_RANGE,
    ) -> None:
        self.path = path
        self.copy = copy
        self.say = report or (lambda _line: None)
        self.scans = scans
        self.max_range = float(max_range)
        self.blocks: list[Block] = []

    def write(self, block: Block) -> None:
        """Keep ``block`` (an MCAP's messages are merged in time order at the end)."""
        self.blocks.append(block)

    def close(self, model: NoveltyModel | None = None) -> None:
        """Write the file; idempotent."""
        if not self.blocks:
            return
        from habsom.io.bag_copy import bag_records
        from habsom.io.mcap_out import write_mcap

        b, self.blocks = self.blocks, []
        novelty = np.concatenate([x.novelty for x in b])
        stamps: list[Any] = [x.stamp_ns for x in b]
        stamp = None if stamps[0] is None else np.concatenate(stamps)
        if stamp is None:
            self.say("note: the input has no time; MCAP messages are 1 s apart from 0")
            stamp = np.arange(len(novelty), dtype=np.int64) * 10**9
        dists: list[Any] = [x.winner_distance for x in b]
        wd = None if dists[0] is None else np.concatenate(dists)
        efficacy = getattr(model, "efficacy", None)
        write_mcap(
            self.path,
            stamp,
            novelty,
            np.concatenate([x.inputs for x in b]),
            winners=np.concatenate([x.winners for x in b]),
            winner_distance=wd,
            threshold=self.schema.threshold,
            efficacy=None if efficacy is None else np.asarray(efficacy, dtype=np.float64),
            copy=bag_records(self.copy, say=self.say) if self.copy is not None else self._scans(),
        )

    def _scans(self) -> Iterator[Record]:
        """``/scan`` from the log read again, where it has times and ranges."""
        if self.scans is None:
            return
        from habsom.errors import TimeWarning
        from habsom.io.mcap_out import scan_records

        with warnings.catch_warnings(), self.scans() as stream:
            warnings.simplefilter("ignore", TimeWarning)  # said when the log was read
            scans = list(stream)
        if not scans or scans[0].stamp_ns is None or stream.kind != "ranges":
            return
        if scans[0].angles is None:
            self.say("note: the log does not say its sensors' bearings: /scan is an even ring")
        yield from scan_records(scans, self.max_range)

    def abort(self) -> None:
        """Write nothing."""
        self.blocks = []


def live_records(result: Scored, *, efficacy: Any = None) -> list[Record]:
    """The result as the messages of :data:`habsom.io.mcap_out.CHANNELS`, serialised, at its
    scan's time: novelty, winner, winner's distance (where known), novel flag, inputs, and
    ``efficacy`` (the map's, where given)."""
    return result_records(
        max(int(result.stamp_ns or 0), 0),
        result.novelty,
        winner=result.winner,
        distance=result.winner_distance,
        novel=result.novel,
        inputs=result.inputs,
        efficacy=None if efficacy is None else np.asarray(efficacy, dtype=np.float64),
    )


class McapRecorder(SinkBase):
    """Record what came in and what went out into one MCAP file (ROS 2 messages, CDR).

    Inputs (the transport's messages, :meth:`observe`) are recorded under their own topics
    and types; outputs on the channels of ``habsom score --out x.mcap``, encoded alike, each
    at its scan's time: novelty, winner, the winner's distance (where the model reports it),
    the novel flag, the model's inputs, and the map's efficacies once, at the last result's
    time, when the recording is closed with its model. The file can be opened in Foxglove,
    read with ``rosbags`` or ``mcap``; one recorded from ROS topics holds the scans, so
    ``habsom score`` scores it again.

    The recording is written into a temporary file beside the target (from :meth:`open`)
    and renamed over it, whole, at :meth:`close` (an MCAP is whole only with its closing
    summary, so there is no renaming mid-run): a run that fails before anything was
    recorded, or is killed, leaves the target as it was.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        distro: str = defaults.DISTRO,
        max_range: float = defaults.MAX_RANGE,
    ) -> None:
        from habsom.sinks.live_file import LiveFile

        self.max_range = float(max_range)
        self._file = LiveFile(path, "wb")  # checked now, created at open()
        self.path: Path = self._file.target
        self.store = _store(distro)
        self._fh: IO[bytes] | None = None
        self._w: Any = None
        self._channels: dict[tuple[str, str], int] = {}
        self._seq = 0
        self._last_ns: int | None = None

    def open(self, schema: Schema) -> None:
        """Start the recording (in its temporary file; the target is untouched)."""
        from mcap.writer import CompressionType, Writer

        super().open(schema)
        if self._fh is not None:
            return
        fh: Any = self._file.open()
        self._fh = fh
        self._w = Writer(fh, compression=CompressionType.NONE)
        self._w.start(profile="ros2", library="habsom")

    def _add(self, rec: Record) -> None:
        if self._fh is None:
            return
        key = (rec.topic, rec.msgtype)
        if key not in self._channels:
            schema = self._w.register_schema(rec.msgtype, "ros2msg", rec.schema.encode())
            self._channels[key] = self._w.register_channel(rec.topic, "cdr", schema)
        self._seq += 1
        self._w.add_message(
            self._channels[key],
            log_time=rec.time_ns,
            data=rec.data,
            publish_time=rec.time_ns,
            sequence=self._seq,
        )

    def message(self, topic: str, msgtype: str, msg: Any, time_ns: int) -> None:
        """Record one message (a ``rosbags`` message object)."""
        if self._fh is None:
            return
        text, _ = self.store.generate_msgdef(msgtype, ros_version=2)
        data = bytes(self.store.serialize_cdr(msg, msgtype))
        self._add(Record(max(int(time_ns), 0), topic, msgtype, str(text), data))

    def observe(self, item: Any) -> None:
        """Record a transport's message, or a replayed scan as ``/scan`` at the bearings it
        carries (:func:`habsom.io.mcap_out.scan_message`)."""
        from habsom.io.stream import Scan

        if isinstance(item, Scan):
            if item.stamp_ns is not None and self._fh is not None:
                from habsom.io.mcap_out import scan_records

                for rec in scan_records([item], self.max_range):
                    self._add(rec)
        elif all(hasattr(item, k) for k in ("topic", "msgtype", "data")):
            self.message(item.topic, item.msgtype, item.data, _time_of(item))

    def write(self, block: Block) -> None:
        """Record the results and the inputs they were made from."""
        for result in block.rows():
            records = live_records(result)
            self._last_ns = records[0].time_ns
            for rec in records:
                self._add(rec)

    def close(self, model: NoveltyModel | None = None) -> None:
        """Record ``model``'s efficacies at the last result's time (where there was a result
        and the model has them), write the summary and close the file."""
        if self._fh is None:
            return
        efficacy = getattr(model, "efficacy", None)
        if efficacy is not None and self._last_ns is not None:
            image = efficacy_image(np.asarray(efficacy, dtype=np.float64), self._last_ns)
            self.message(EFFICACY_TOPIC, CHANNELS[EFFICACY_TOPIC], image, self._last_ns)
        self._fh = None
        try:
            self._w.finish()
        except BaseException:
            self._file.discard()
            raise
        self._file.commit()

    def abort(self) -> None:
        """Close what was recorded (a recording keeps what it had); where nothing was, drop
        it (the target left as it was)."""
        if self._fh is not None and self._seq == 0:
            self._fh = None
            self._file.discard()
            return
        self.close(None)


def _time_of(msg: Any) -> int:
    from habsom.live.messages import stamp_ns

    try:
        return stamp_ns(msg.data, time.time_ns())
    except ValueError:
        return time.time_ns()


def make(context: SinkContext) -> SinkBase | None:
    """The MCAP file of ``out`` (batch), or the recording of a live run."""
    live = context.live
    if live is not None:
        if live.record is None:
            return None
        return McapRecorder(
            live.record, distro=live.distro, max_range=context.config.present.max_range
        )
    if context.out_suffix != ".mcap":
        return None
    config = context.config
    copy = context.source if config.output.copy_topics else None
    out: Any = config.output.out
    source = context.source
    scans = None
    if copy is None and isinstance(source, (str, os.PathLike)):
        from habsom.io.stream import iter_scans

        def scans() -> ScanStream:
            return iter_scans(source, config.fmt, config.read_options())

    return McapSink(
        out, copy=copy, report=context.report, scans=scans, max_range=config.present.max_range
    )
