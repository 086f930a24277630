"""ROS 2 message types of the fcctl logs: the Humble store plus fcctl's own messages."""

from __future__ import annotations

from collections.abc import Iterable
from functools import cache, lru_cache
from importlib.resources import files
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

#: Full type name of the controller state message (`msg/ControllerState.msg`).
CONTROLLER_STATE = "fcctl_msgs/msg/ControllerState"
#: §2 messages: the interface, the tracked object, the impedance adaptation.
INTERFACE_STATE = "fcctl_msgs/msg/InterfaceState"
OBJECT_TRACKING = "fcctl_msgs/msg/ObjectTracking"
IMPEDANCE_STATE = "fcctl_msgs/msg/ImpedanceState"
#: `fcctl drive`'s timing: each robot packet and its answer, each controller cycle.
DRIVE_ROBOT = "fcctl_msgs/msg/DriveRobot"
DRIVE_CONTROLLER = "fcctl_msgs/msg/DriveController"

#: Every fcctl message type, registered in `typestore()`.
FCCTL_TYPES = (
    CONTROLLER_STATE,
    INTERFACE_STATE,
    OBJECT_TRACKING,
    IMPEDANCE_STATE,
    DRIVE_ROBOT,
    DRIVE_CONTROLLER,
)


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


def definitions_typestore(definitions: Iterable[tuple[str, str]]) -> Typestore:
    """A typestore of exactly the types that (msgtype, ros2msg text) pairs define, as a log's
    MCAP schemas give them (each text followed by its dependencies).

    Reading a log with its own definitions decodes it as it was written, and costs a third of
    building the Humble store (`typestore`: ~0.08 s, each `fcctl plot` pays it), which loads
    every ROS 2 type. The same definitions give the same (cached) store.

    Raises:
        rosbags.typesys.TypesysError: a text that does not parse, two that define one type
            differently, or a type used and not defined.
    """
    return _definitions_typestore(tuple(sorted(set(definitions))))


@lru_cache(maxsize=8)
def _definitions_typestore(definitions: tuple[tuple[str, str], ...]) -> Typestore:
    store = get_typestore(Stores.EMPTY)
    for msgtype, text in definitions:
        store.register(get_types_from_msg(text, msgtype))
    pending, seen = [msgtype for msgtype, _ in definitions], set()
    while pending:  # every type the definitions use is defined by them
        msgtype = pending.pop()
        if msgtype in seen:
            continue
        seen.add(msgtype)
        if msgtype not in store.fielddefs:
            raise TypesysError(f"the definitions use {msgtype} but do not define it")
        for _, field in store.fielddefs[msgtype][1]:
            while field[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
                field = field[1][0]
            if field[0] == Nodetype.NAME:
                pending.append(field[1])
    return store
