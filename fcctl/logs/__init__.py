"""Logs: one rosbag2 directory (MCAP, CDR, ros2msg schemas) per stage, written and read back.

`write_stage` (`fcctl.logs.writer`) turns a `StageRecord` into a bag with the topics of
docs/design.md §5 (`fcctl.logs.topics`), encoding every topic in bulk (`fcctl.logs.cdr`);
`read_stage` (`fcctl.logs.reader`) decodes it back in bulk with the same layouts. What goes
into which topic's fields is the signal table's (`fcctl.signals`). `typestore()` is the ROS 2
Humble typestore with fcctl's messages registered (`fcctl.logs.types`).

The names are imported from their modules on first use (PEP 562): `fcctl simulate` writes
logs without loading the reader (rosbags' AnyReader and its dependencies).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names as mypy and editors see them
    from fcctl.logs.cdr import CdrLayout, EncodedMessages
    from fcctl.logs.errors import LogError
    from fcctl.logs.reader import pose_rows, read_stage, read_topic
    from fcctl.logs.topics import OPTIONAL_TOPICS, TOPICS, Topic
    from fcctl.logs.types import CONTROLLER_STATE, typestore
    from fcctl.logs.writer import write_stage

#: Exported name → the module that defines it.
_MODULES = {
    "CdrLayout": "cdr",
    "EncodedMessages": "cdr",
    "LogError": "errors",
    "pose_rows": "reader",
    "read_stage": "reader",
    "read_topic": "reader",
    "OPTIONAL_TOPICS": "topics",
    "TOPICS": "topics",
    "Topic": "topics",
    "CONTROLLER_STATE": "types",
    "typestore": "types",
    "write_stage": "writer",
}

__all__ = [
    "CONTROLLER_STATE",
    "OPTIONAL_TOPICS",
    "TOPICS",
    "CdrLayout",
    "EncodedMessages",
    "LogError",
    "Topic",
    "pose_rows",
    "read_stage",
    "read_topic",
    "typestore",
    "write_stage",
]


def __getattr__(name: str) -> Any:
    if name not in _MODULES:
        raise AttributeError(f"module 'fcctl.logs' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f"fcctl.logs.{_MODULES[name]}"), name)
    globals()[name] = value  # once imported, an attribute like any other
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
