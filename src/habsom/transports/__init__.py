"""ROS 2 wire-protocol transports: DDS (Cyclone DDS) and Zenoh (rmw_zenoh), without ROS 2.

>>> from habsom.transports import open_transport
>>> open_transport("carrier-pigeon")
Traceback (most recent call last):
    ...
habsom.transports.base.TransportError: unknown transport 'carrier-pigeon': choose 'dds' or 'zenoh'
"""

from habsom.transports._ros import typestore
from habsom.transports.base import Message, Transport, TransportError, open_transport

__all__ = ["Message", "Transport", "TransportError", "open_transport", "typestore"]
