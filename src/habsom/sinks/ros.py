"""ROS topics out: each live result published on the transport it came from."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from habsom import defaults
from habsom.live.messages import BOOL, FLOAT32, INT32, OUTPUT_TOPICS
from habsom.sinks.base import Block, SinkBase

if TYPE_CHECKING:
    from habsom.pipeline.record import Scored
    from habsom.sinks import SinkContext

__all__ = ["TransportSink", "make", "output_messages"]

_NOVELTY, _WINNER, _NOVEL = OUTPUT_TOPICS


def output_messages(result: Scored, store: Any) -> dict[str, Any]:
    """The result as ROS messages, by topic: Float32 novelty, Int32 winner, Bool novel."""
    T = store.types
    return {
        _NOVELTY: T[FLOAT32](data=float(result.novelty)),
        _WINNER: T[INT32](data=int(result.winner)),
        _NOVEL: T[BOOL](data=bool(result.novel)),
    }


class TransportSink(SinkBase):
    """Publish each result on a transport: ``/habsom/novelty``, ``/habsom/winner``,
    ``/habsom/novel``."""

    def __init__(self, transport: Any, *, distro: str = defaults.DISTRO) -> None:
        from habsom.sinks.mcap import _store

        self.transport = transport
        self.store = _store(distro)
        for topic, msgtype in OUTPUT_TOPICS.items():
            transport.advertise(topic, msgtype)

    def write(self, block: Block) -> None:
        """Publish the three messages of each result."""
        for result in block.rows():
            for topic, msg in output_messages(result, self.store).items():
                self.transport.publish(topic, OUTPUT_TOPICS[topic], msg)


def make(context: SinkContext) -> TransportSink | None:
    """Where a live run listens on a transport: publish back on it."""
    live = context.live
    if live is None or live.transport is None:
        return None
    return TransportSink(live.transport, distro=live.distro)
