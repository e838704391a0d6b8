"""Novelty on a running robot: feed messages, get novelty; sources, sinks and the live loop.

For your own node (``rclpy`` included), :class:`LiveScorer` is all there is::

    scorer = LiveScorer(NoveltyFilter.load("filter.npz"), ScoreConfig(sectors=16))
    def on_scan(msg):                       # an rclpy or rosbags LaserScan
        result = scorer.feed(msg)
        if result is not None:
            publish(result.novelty)

``habsom live`` is :func:`habsom.live.runner.run` over a replayed log or ROS 2 topics (DDS,
Zenoh), publishing ``/habsom/novelty`` (``std_msgs/Float32``), ``/habsom/winner``
(``std_msgs/Int32``) and ``/habsom/novel`` (``std_msgs/Bool``).
"""

from __future__ import annotations

from habsom.live.messages import OUTPUT_TOPICS, MessageError
from habsom.live.scorer import LiveCounts, LiveResult, LiveScorer

__all__ = ["OUTPUT_TOPICS", "LiveCounts", "LiveResult", "LiveScorer", "MessageError"]
