"""Where live results go: back onto the transport, into a CSV, into an MCAP recording.

Live outputs are written as they come (a row, a message at a time, flushed), so a run that
is killed keeps everything it had scored; the model's state is what is saved atomically
(:class:`habsom.live.runner.StateKeeper`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import IO, Any, Protocol

import numpy as np

from habsom import defaults
from habsom.io.mcap_out import CHANNELS, EFFICACY_TOPIC, Record, efficacy_image, result_records
from habsom.live.messages import BOOL, FLOAT32, INT32, OUTPUT_TOPICS
from habsom.live.scorer import LiveResult

__all__ = ["CsvSink", "McapRecorder", "Sink", "TransportSink", "live_records", "output_messages"]

_NOVELTY, _WINNER, _NOVEL = OUTPUT_TOPICS


def _store(distro: str = defaults.DISTRO) -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(getattr(Stores, f"ROS2_{distro.upper()}"))


def output_messages(result: LiveResult, store: Any) -> dict[str, Any]:
    """The result as ROS messages, by topic: Float32 novelty, Int32 winner, Bool novel."""
    T = store.types
    return {
        _NOVELTY: T[FLOAT32](data=float(result.novelty)),
        _WINNER: T[INT32](data=int(result.winner)),
        _NOVEL: T[BOOL](data=bool(result.novel)),
    }


def live_records(result: LiveResult, *, efficacy: Any = None) -> list[Record]:
    """The result as the messages of :data:`habsom.io.mcap_out.CHANNELS`, serialised, at its
    scan's time: novelty, winner, winner's distance (where known), novel flag, inputs, and
    ``efficacy`` (the map's, where given)."""
    return result_records(
        max(int(result.stamp_ns), 0),
        result.novelty,
        winner=result.winner,
        distance=result.winner_distance,
        novel=result.novel,
        inputs=result.inputs,
        efficacy=None if efficacy is None else np.asarray(efficacy, dtype=np.float64),
    )


class Sink(Protocol):
    """Something that takes every result (and may look at every input message)."""

    def write(self, result: LiveResult) -> None:
        """Take one result."""
        ...

    def close(self) -> None:
        """Finish (flush, close files); idempotent."""
        ...


class TransportSink:
    """Publish each result on a transport: ``/habsom/novelty``, ``/habsom/winner``,
    ``/habsom/novel``."""

    def __init__(self, transport: Any, *, distro: str = defaults.DISTRO) -> None:
        self.transport = transport
        self.store = _store(distro)
        for topic, msgtype in OUTPUT_TOPICS.items():
            transport.advertise(topic, msgtype)

    def write(self, result: LiveResult) -> None:
        """Publish the three messages of ``result``."""
        for topic, msg in output_messages(result, self.store).items():
            self.transport.publish(topic, OUTPUT_TOPICS[topic], msg)

    def close(self) -> None:
        """Nothing to close: the transport's owner closes it."""


class CsvSink:
    """One row per result, flushed as it is written: ``time_s, novelty, winner, novel``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        from habsom._atomic import check_target

        self.path = check_target(path)
        self._fh: IO[str] | None = self.path.open("w", encoding="utf-8", newline="")
        self._fh.write("time_s,novelty,winner,novel\n")

    def write(self, result: LiveResult) -> None:
        """Append one row."""
        if self._fh is None:
            return
        self._fh.write(
            f"{result.stamp_ns / 1e9!r},{result.novelty!r},{result.winner},{int(result.novel)}\n"
        )
        self._fh.flush()

    def close(self) -> None:
        """Close the file."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


class McapRecorder:
    """Record what came in and what went out into one MCAP file (ROS 2 messages, CDR).

    Inputs are recorded under their own topics and types; outputs on the channels of
    ``habsom score --out x.mcap`` (:data:`habsom.io.mcap_out.CHANNELS`), encoded alike, each
    at its scan's time: novelty, winner, the winner's distance (where the model reports it),
    the novel flag, the model's inputs, and the map's efficacies once, at the last result's
    time, when the recording is closed with its model. The file can be opened in Foxglove,
    read with ``rosbags`` or ``mcap``; one recorded from ROS topics holds the scans, so
    ``habsom score`` scores it again.
    """

    def __init__(self, path: str | os.PathLike[str], *, distro: str = defaults.DISTRO) -> None:
        from mcap.writer import CompressionType, Writer

        from habsom._atomic import check_target

        self.path: Path = check_target(path)
        self.store = _store(distro)
        self._fh: IO[bytes] | None = self.path.open("wb")
        self._w = Writer(self._fh, compression=CompressionType.NONE)
        self._w.start(profile="ros2", library="habsom")
        self._channels: dict[tuple[str, str], int] = {}
        self._seq = 0
        self._last_ns: int | None = None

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

    def write(self, result: LiveResult) -> None:
        """Record one result and the inputs it was made from."""
        records = live_records(result)
        self._last_ns = records[0].time_ns
        for rec in records:
            self._add(rec)

    def close(self, model: Any = None) -> None:
        """Record ``model``'s efficacies at the last result's time (where there was a result
        and the model has them), write the summary and close the file."""
        if self._fh is None:
            return
        efficacy = getattr(model, "efficacy", None)
        if efficacy is not None and self._last_ns is not None:
            image = efficacy_image(np.asarray(efficacy, dtype=np.float64), self._last_ns)
            self.message(EFFICACY_TOPIC, CHANNELS[EFFICACY_TOPIC], image, self._last_ns)
        self._w.finish()  # type: ignore[no-untyped-call]  # mcap ships no annotation
        self._fh.close()
        self._fh = None
