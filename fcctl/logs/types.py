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


def controller_state_definition() -> str:
    """Text of `ControllerState.msg`, as shipped in the package."""
    return files("fcctl.logs").joinpath("msg", "ControllerState.msg").read_text(encoding="utf-8")


@cache
def typestore() -> Typestore:
    """ROS 2 Humble typestore with `fcctl_msgs/msg/ControllerState` registered.

    The store is created once per process and shared; register further types into a store
    of your own (``get_typestore(Stores.ROS2_HUMBLE)``), not into this one.
    """
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(controller_state_definition(), CONTROLLER_STATE))
    return store
