"""The robot description a stage log carries: the arm's URDF plus the set-up of the config.

The shipped arm URDF (configs/robots/*.urdf) describes the arm alone, so that Pinocchio's model
of it (`fcctl.model.arm.load_arm`) is the robot controller's and nothing else. A Foxglove or
RViz user wants the whole cell, so `stage_description` composes one URDF of it, rooted at the
TF frame ``world``: world → the arm's root link (fixed, `robot.base_pose`), the arm's links and
joints as they are in its URDF (visuals included), and what the config mounts on the flange and
puts in front of the robot, with visuals sized from the config:

- ``sensor`` (fixed to the flange, `sensor.flange_to_sensor`): the housing of the sensor's
  fixed side with the two measurement units;
- ``sensor_moving`` (a floating joint: the deflection ˢT_s'): the moving flange with the
  spring studs and the tool on it: its frame (the envelope of `tool.inertia`) and five
  screwdrivers, the first one's tip at the tcp (`tool.tcp_offset`);
- ``tcp`` (the nominal tcp a, fixed to ``sensor``) and ``tcp_real`` (the real tcp a', fixed
  to ``sensor_moving``), small spheres;
- ``sensor_moving_exaggerated`` (floating, child of ``sensor``): a translucent copy of the
  moving flange and the tool, which the log moves by the deflection × an exaggeration factor;
- ``object`` (the object's contact frame, floating when the object moves, else fixed): the
  wheel hub, its brake disc and a piece of the car body behind it.

Link names are the TF frames (`fcctl.signals`); `StageDescription` tells which transforms are
fixed (for /tf_static) and which move (for /tf).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from fcctl.config.urdf import MOVABLE, Urdf, UrdfError, UrdfJoint, read_urdf
from fcctl.errors import ConfigError
from fcctl.model.arm import MountGeometry
from fcctl.signals import (
    EXAGGERATED_FRAME,
    OBJECT_FRAME,
    SENSOR_FRAME,
    SENSOR_MOVING_FRAME,
    TCP_FRAME,
    TCP_REAL_FRAME,
    WORLD_FRAME,
)


@dataclass(frozen=True)
class PlacedJoint:
    """A joint of the arm's URDF (`fcctl.config.urdf`) with its origin (the child link's frame
    in the parent's at position 0) and its axis."""

    joint: UrdfJoint
    origin: pin.SE3
    axis: np.ndarray


@dataclass(frozen=True)
class StageDescription:
    """The composed URDF and its transforms.

    Attributes:
        text: the URDF, rooted at ``world``.
        fixed: (parent, child, ᵖT_c) of every fixed joint, for /tf_static.
        arm_joints: the arm's moving joints, in URDF order.
        object_moves: world → object is a floating joint (on /tf) rather than fixed.
    """

    text: str
    fixed: tuple[tuple[str, str, pin.SE3], ...]
    arm_joints: tuple[PlacedJoint, ...]
    object_moves: bool


def origin_of(element: ET.Element | None) -> pin.SE3:
    """The transform of a URDF ``<origin xyz rpy>`` (identity when absent)."""
    if element is None:
        return pin.SE3.Identity()
    xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), np.array(xyz))


def placed_joints(urdf: Urdf, robot: ET.Element) -> list[PlacedJoint]:
    """The joints of `urdf` (checked to be an arm's tree) with the origins and axes of the
    parsed document `robot`, in file order."""
    elements = {joint.get("name"): joint for joint in robot.findall("joint")}
    placed = []
    for joint in urdf.joints:
        element = elements[joint.name]
        axis = element.find("axis")
        text = axis.get("xyz", "1 0 0") if axis is not None else "1 0 0"
        axis_values = np.array([float(v) for v in text.split()])
        placed.append(PlacedJoint(joint, origin_of(element.find("origin")), axis_values))
    return placed


# -- geometry -------------------------------------------------------------------------------

#: Materials of the set-up's visuals (rgba); the arm's own come from its URDF.
MATERIALS = {
    "floor": "0.80 0.80 0.78 1",
    "sensor_housing": "0.20 0.35 0.60 1",
    "sensor_flange": "0.55 0.70 0.90 1",
    "spring_stud": "0.85 0.75 0.20 1",
    "tool_frame": "0.35 0.35 0.38 1",
    "screwdriver": "0.10 0.10 0.10 1",
    "screwdriver_bit": "0.75 0.75 0.78 1",
    "exaggerated": "0.10 0.80 0.80 0.45",
    "tcp_nominal": "0.10 0.30 1.00 1",
    "tcp_real": "1.00 0.10 0.10 1",
    "hub": "0.62 0.62 0.60 1",
    "brake_disc": "0.45 0.42 0.40 1",
    "car_body": "0.70 0.10 0.12 1",
}
_ALONG_X = pin.rpy.rpyToMatrix(0.0, math.pi / 2, 0.0)  # a URDF cylinder's axis is its z
_SENSOR_RADIUS, _STUD_RADIUS, _STUDS = 0.25, 0.2, 6  # the §5 sensor: 2 × 3 springs, r = 0.2 m
_SCREWDRIVERS, _BOLT_CIRCLE = 5, 0.057  # five screwdrivers on the hub's bolt circle


@dataclass(frozen=True)
class _Part:
    """A visual: a primitive (``box``, ``cylinder``, ``sphere``) and its attributes, its
    placement in the link frame, its material."""

    geometry: str
    size: dict[str, str]
    at: pin.SE3
    material: str


def _numbers(values: Sequence[float] | np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def _placed(xyz: Sequence[float] | np.ndarray, rotation: np.ndarray | None = None) -> pin.SE3:
    return pin.SE3(np.eye(3) if rotation is None else rotation, np.asarray(xyz, dtype=float))


def _box(size: Sequence[float], xyz: Sequence[float] | np.ndarray, material: str) -> _Part:
    return _Part("box", {"size": _numbers(size)}, _placed(xyz), material)


def _cylinder(radius: float, length: float, at: pin.SE3, material: str) -> _Part:
    return _Part("cylinder", {"radius": repr(radius), "length": repr(length)}, at, material)


def _sphere(radius: float, material: str) -> _Part:
    return _Part("sphere", {"radius": repr(radius)}, pin.SE3.Identity(), material)


def _origin(parent: ET.Element, transform: pin.SE3) -> None:
    ET.SubElement(
        parent,
        "origin",
        xyz=_numbers(transform.translation),
        rpy=_numbers(pin.rpy.matrixToRpy(transform.rotation)),
    )


def _link(robot: ET.Element, name: str, parts: Sequence[_Part]) -> None:
    link = ET.SubElement(robot, "link", name=name)
    for part in parts:
        visual = ET.SubElement(link, "visual")
        _origin(visual, part.at)
        ET.SubElement(ET.SubElement(visual, "geometry"), part.geometry, part.size)
        ET.SubElement(visual, "material", name=part.material)


def _joint(
    robot: ET.Element, name: str, kind: str, parent: str, child: str, origin: pin.SE3
) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type=kind)
    _origin(joint, origin)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)


def _sensor_housing() -> list[_Part]:
    """The sensor's fixed side (sensor axes, x along the tool): a disc between the flange and
    the springs, and the two measurement units at the centre."""
    parts = [_cylinder(_SENSOR_RADIUS, 0.05, _placed((-0.045, 0, 0), _ALONG_X), "sensor_housing")]
    for y in (-0.07, 0.07):
        parts.append(_cylinder(0.05, 0.05, _placed((0.0, y, 0.0), _ALONG_X), "sensor_housing"))
    return parts


def _moving_flange(material: str | None) -> list[_Part]:
    """The moving flange and the spring studs between it and the housing (2 × 3 springs on
    r = 0.2 m, as the §5 sensor)."""
    parts = [
        _cylinder(_SENSOR_RADIUS, 0.03, _placed((0.04, 0, 0), _ALONG_X),
                  material or "sensor_flange")
    ]  # fmt: skip
    for k in range(_STUDS):
        angle = 2 * math.pi * k / _STUDS
        centre = (0.0, _STUD_RADIUS * math.cos(angle), _STUD_RADIUS * math.sin(angle))
        parts.append(_cylinder(0.018, 0.05, _placed(centre, _ALONG_X), material or "spring_stud"))
    return parts


def _tool(mount: MountGeometry, material: str | None) -> list[_Part]:
    """The tool on the moving flange (sensor axes: x down the tool, z toward the object).

    Five screwdrivers along the tcp's z on a bolt circle, the first one's bit tip at the tcp;
    a carrier plate behind them; a bar from the moving flange to the carrier; a cross plate
    as wide as the envelope of the tool's inertia (a solid box of the tool's mass with that
    inertia about its centre of mass).
    """
    inertia = np.asarray(mount.tool_inertia.inertia)
    ixx, iyy, izz = np.diag(inertia)
    factor = 6.0 / float(mount.tool_inertia.mass)
    width = math.sqrt(max(factor * (ixx + izz - iyy), 1e-4))  # the envelope along y
    com = np.asarray(mount.tool_inertia.lever)
    tip = np.asarray(mount.T_s_a.translation)
    rotation = np.asarray(mount.T_s_a.rotation)
    axis = rotation[:, 2]
    centre = tip - _BOLT_CIRCLE * rotation[:, 0]
    body, bit = 0.19, 0.05
    along = _frame_with_z(axis)
    parts = []
    for k in range(_SCREWDRIVERS):
        angle = 2 * math.pi * k / _SCREWDRIVERS
        point = centre + _BOLT_CIRCLE * (
            math.cos(angle) * rotation[:, 0] + math.sin(angle) * rotation[:, 1]
        )
        parts.append(
            _cylinder(
                0.004, bit, _placed(point - axis * bit / 2, along), material or "screwdriver_bit"
            )
        )
        parts.append(
            _cylinder(
                0.028,
                body,
                _placed(point - axis * (bit + body / 2), along),
                material or "screwdriver",
            )
        )
    carrier = centre - axis * (bit + body + 0.015)
    side = 2 * _BOLT_CIRCLE + 0.08
    frame = material or "tool_frame"
    parts.append(
        _Part("box", {"size": _numbers((side, side, 0.03))}, _placed(carrier, along), frame)
    )
    start, stop = 0.055, float(carrier[0])
    parts.append(
        _box(
            (max(stop - start, 0.02), 0.10, 0.06),
            ((start + stop) / 2, float(carrier[1]), float(carrier[2])),
            frame,
        )
    )
    parts.append(
        _box((0.04, width, 0.04), (float(com[0]), float(com[1]), float(carrier[2])), frame)
    )
    return parts  # fmt: skip


def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is `z` (a cylinder along `z`)."""
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(z, x), z))


def _hub() -> list[_Part]:
    """The wheel hub behind the contact frame (object z points into it), its brake disc and a
    piece of the car body."""
    return [
        _cylinder(0.085, 0.05, _placed((0, 0, 0.025)), "hub"),
        _cylinder(0.16, 0.025, _placed((0, 0, 0.0625)), "brake_disc"),
        _box((0.9, 1.2, 0.02), (0.0, 0.0, 0.2), "car_body"),
    ]


# -- composition ----------------------------------------------------------------------------


def stage_description(
    urdf: str | Path,
    flange: str,
    T_w_b: pin.SE3,
    mount: MountGeometry,
    T_w_o: pin.SE3,
    *,
    object_moves: bool,
) -> StageDescription:
    """The URDF of the cell: world, the arm of `urdf` at `T_w_b`, sensor, tool, tcps, the
    exaggerated copy and the object at `T_w_o` (see the module's docstring).

    Raises:
        ConfigError: the URDF cannot be read, has no single root link or no link `flange`,
            or already has a link named like one of the frames added.
    """
    source = str(urdf)
    try:
        arm = read_urdf(Path(source))
        robot = ET.parse(source).getroot()
        joints = placed_joints(arm, robot)
    except (OSError, ET.ParseError, UrdfError, ValueError) as exc:
        raise ConfigError.single(
            source, f"cannot read the URDF: {exc}", path="robot.urdf"
        ) from None
    children = {joint.child for joint in arm.joints}
    roots = [link for link in arm.links if link not in children]
    added = (WORLD_FRAME, SENSOR_FRAME, SENSOR_MOVING_FRAME, TCP_FRAME, TCP_REAL_FRAME,
             EXAGGERATED_FRAME, OBJECT_FRAME)  # fmt: skip
    if clash := sorted(set(arm.links) & set(added)):
        raise ConfigError.single(
            source, f"links named like fcctl's frames: {', '.join(clash)}", path="robot.urdf"
        )
    if flange not in arm.links:
        raise ConfigError.single(source, f"no link named {flange!r}", path="robot.flange_frame")
    (root,) = roots  # read_urdf checked the links are one tree

    cell = ET.Element("robot", name=f"{robot.get('name', 'robot')}_fcctl_cell")
    cell.append(
        ET.Comment(f" composed by fcctl from {Path(source).name} and the experiment config ")
    )
    for material in robot.findall("material"):
        cell.append(material)
    for name, rgba in MATERIALS.items():
        ET.SubElement(ET.SubElement(cell, "material", name=name), "color", rgba=rgba)
    _link(
        cell,
        WORLD_FRAME,
        [_Part("box", {"size": "3.0 3.0 0.01"}, _placed((1.0, 0.0, -0.005)), "floor")],
    )
    fixed: list[tuple[str, str, pin.SE3]] = [(WORLD_FRAME, root, T_w_b)]
    _joint(cell, f"{WORLD_FRAME}_{root}", "fixed", WORLD_FRAME, root, T_w_b)
    for element in (*robot.findall("link"), *robot.findall("joint")):
        cell.append(element)
    fixed += [(p.joint.parent, p.joint.child, p.origin) for p in joints if p.joint.type == "fixed"]

    T_s_a = mount.T_s_a
    _link(cell, SENSOR_FRAME, _sensor_housing())
    _link(cell, SENSOR_MOVING_FRAME, [*_moving_flange(None), *_tool(mount, None)])
    _link(cell, TCP_FRAME, [_sphere(0.008, "tcp_nominal")])
    _link(cell, TCP_REAL_FRAME, [_sphere(0.006, "tcp_real")])
    _link(cell, EXAGGERATED_FRAME, [*_moving_flange("exaggerated"), *_tool(mount, "exaggerated")])
    _link(cell, OBJECT_FRAME, _hub())
    identity = pin.SE3.Identity()
    for name, kind, parent, child, origin in (
        ("sensor_mount", "fixed", flange, SENSOR_FRAME, mount.T_f_s),
        ("sensor_deflection", "floating", SENSOR_FRAME, SENSOR_MOVING_FRAME, identity),
        ("tcp_nominal", "fixed", SENSOR_FRAME, TCP_FRAME, T_s_a),
        ("tcp_real", "fixed", SENSOR_MOVING_FRAME, TCP_REAL_FRAME, T_s_a),
        ("sensor_deflection_exaggerated", "floating", SENSOR_FRAME, EXAGGERATED_FRAME, identity),
        ("object", "floating" if object_moves else "fixed", WORLD_FRAME, OBJECT_FRAME,
         identity if object_moves else T_w_o),
    ):  # fmt: skip
        _joint(cell, name, kind, parent, child, origin)
        if kind == "fixed":
            fixed.append((parent, child, origin))
    ET.indent(cell)
    text = '<?xml version="1.0"?>\n' + ET.tostring(cell, encoding="unicode") + "\n"
    return StageDescription(
        text, tuple(fixed), tuple(p for p in joints if p.joint.type in MOVABLE), object_moves
    )
