"""open_transport: the one entry point checks its arguments before opening anything."""

from __future__ import annotations

import pytest

from habsom.transports import Message, TransportError, open_transport


def test_unknown_kind_is_named() -> None:
    with pytest.raises(TransportError, match="unknown transport 'ros3'"):
        open_transport("ros3")


@pytest.mark.parametrize("domain_id", [-1, 233, 1.5, True, "0"])
def test_domain_id_out_of_range_is_refused(domain_id: object) -> None:
    with pytest.raises(TransportError, match="domain_id must be an integer from 0 to 232"):
        open_transport("dds", domain_id=domain_id)  # type: ignore[arg-type]


def test_message_is_frozen() -> None:
    msg = Message(topic="/scan", msgtype="std_msgs/msg/Float32", recv_ns=1, data=None)
    with pytest.raises(AttributeError):
        msg.topic = "/other"  # type: ignore[misc]
