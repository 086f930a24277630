"""Logs: one rosbag2 directory (MCAP, CDR, ros2msg schemas) per stage, written and read back.

`typestore()` is the ROS 2 Humble typestore with fcctl's `ControllerState` message registered;
`CdrLayout` encodes many messages of one topic in bulk.
"""

from fcctl.logs.cdr import CdrLayout, EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.types import CONTROLLER_STATE, typestore

__all__ = ["CONTROLLER_STATE", "CdrLayout", "EncodedMessages", "LogError", "typestore"]
