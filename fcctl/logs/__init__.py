"""Logs: one rosbag2 directory (MCAP, CDR, ros2msg schemas) per stage, written and read back.

`write_stage` turns a `StageRecord` into a bag with the topics of DESIGN.md §5, encoding every
topic in bulk (`fcctl.logs.cdr`); `read_stage` reads it back with rosbags. `typestore()` is the
ROS 2 Humble typestore with fcctl's `ControllerState` message registered.
"""

from fcctl.logs.bag import TOPICS, Topic, pose_rows, read_stage, read_topic, write_stage
from fcctl.logs.cdr import CdrLayout, EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.types import CONTROLLER_STATE, typestore

__all__ = [
    "CONTROLLER_STATE",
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
