"""ROS 2 message types of the fcctl logs: the Humble store plus fcctl's own messages."""

from __future__ import annotations

from functools import cache
from importlib.resources import files
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: Full type name of the controller state message (`msg/ControllerState.msg`).
CONTROLLER_STATE = "fcctl_msgs/msg/ControllerState"
#: §2 messages: the interface, the tracked object, the impedance adaptation.
INTERFACE_STATE = "fcctl_msgs/msg/InterfaceState"
OBJECT_TRACKING = "fcctl_msgs/msg/ObjectTracking"
IMPEDANCE_STATE = "fcctl_msgs/msg/ImpedanceState"

#: Every fcctl message type, registered in `typestore()`.
FCCTL_TYPES = (CONTROLLER_STATE, INTERFACE_STATE, OBJECT_TRACKING, IMPEDANCE_STATE)


def message_definition(msgtype: str) -> str:
    """Text of an fcctl message's `.msg` file, as shipped in the package."""
    name = msgtype.rpartition("/")[2]
    return files("fcctl.logs").joinpath("msg", f"{name}.msg").read_text(encoding="utf-8")


def controller_state_definition() -> str:
    """Text of `ControllerState.msg`, as shipped in the package."""
    return message_definition(CONTROLLER_STATE)


@cache
def typestore() -> Typestore:
    """ROS 2 Humble typestore with fcctl's messages (`FCCTL_TYPES`) registered.

    The store is created once per process and shared; register further types into a store
    of your own (``get_typestore(Stores.ROS2_HUMBLE)``), not into this one.
    """
    store = get_typestore(Stores.ROS2_HUMBLE)
    for msgtype in FCCTL_TYPES:
        store.register(get_types_from_msg(message_definition(msgtype), msgtype))
    return store
