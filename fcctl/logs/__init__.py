"""Logs: one rosbag2 directory (MCAP, CDR, ros2msg schemas) per stage, written and read back.

`write_stage` (`fcctl.logs.writer`) turns a `StageRecord` into a bag with the topics of
docs/design.md §5 (`fcctl.logs.topics`), encoding every topic in bulk (`fcctl.logs.cdr`);
`read_stage` (`fcctl.logs.reader`) decodes it back in bulk with the same layouts. What goes
into which topic's fields is the signal table's (`fcctl.signals`). `typestore()` is the ROS 2
Humble typestore with fcctl's messages registered (`fcctl.logs.types`).
"""

from fcctl.logs.cdr import CdrLayout, EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.reader import pose_rows, read_stage, read_topic
from fcctl.logs.topics import OPTIONAL_TOPICS, TOPICS, Topic
from fcctl.logs.types import CONTROLLER_STATE, typestore
from fcctl.logs.writer import write_stage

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
