"""The messages of a bag or MCAP file as ROS 2 records, to copy beside habsom's outputs.

A ROS 1 bag's messages are converted field by field to their ROS 2 types (a ``Header``
loses its ``seq``); a message type that has no ROS 2 counterpart with the same fields is not
copied, and said so once per topic.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from habsom.io.mcap_out import Record, msgdef

__all__ = ["bag_records", "to_store"]


def to_store(msg: Any, store: Any) -> Any:
    """``msg`` (a ``rosbags`` message object) rebuilt with the types of ``store``.

    Raises
    ------
    KeyError
        ``store`` has no such type, or a field it needs is missing from ``msg``.
    """
    cls = store.types[msg.__msgtype__]
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name.startswith("__"):
            continue
        if not hasattr(msg, f.name):
            raise KeyError(f"{msg.__msgtype__} has no field {f.name}")
        v = getattr(msg, f.name)
        if hasattr(v, "__msgtype__"):
            v = to_store(v, store)
        elif isinstance(v, list) and v and hasattr(v[0], "__msgtype__"):
            v = [to_store(x, store) for x in v]
        kwargs[f.name] = v
    return cls(**kwargs)


def bag_records(
    path: str | os.PathLike[str], *, say: Callable[[str], None] | None = None
) -> Iterator[Record]:
    """Every message of the bag at ``path`` as a ROS 2 :class:`Record`, in time order (the
    bag's log time)."""
    from rosbags.typesys import Stores, get_typestore

    from habsom.io.rosbag import open_bag

    stores = [get_typestore(Stores.ROS2_JAZZY), get_typestore(Stores.ROS2_HUMBLE)]
    note = say or (lambda _line: None)
    with open_bag(Path(path)) as (reader, _):
        chosen: dict[int, tuple[Any, str] | None] = {}
        conns = sorted(reader.connections, key=lambda c: c.id)
        for conn, t, raw in reader.messages(connections=conns):
            key = conn.id
            msg = reader.deserialize(raw, conn.msgtype)
            if key not in chosen:
                chosen[key] = None
                for store in stores:
                    try:
                        to_store(msg, store)
                    except (KeyError, TypeError):
                        continue
                    chosen[key] = (store, msgdef(conn.msgtype, store))
                    break
                if chosen[key] is None:
                    note(f"note: {conn.topic} ({conn.msgtype}) has no ROS 2 type to copy it as")
            got = chosen[key]
            if got is None:
                continue
            store, schema = got
            data = bytes(store.serialize_cdr(to_store(msg, store), conn.msgtype))
            yield Record(int(t), conn.topic, conn.msgtype, schema, data)
