"""The `drive` section: the wire formats of real robots' and sensors' real-time interfaces.

What `fcctl drive` needs to speak to a robot controller or a sensor exactly as it
is configured on the other side: KUKA RSI's element names, Type attribute, units and kind
of correction, as the RSI configuration file on the robot says; ABB EGM's packet limit;
the ATI Net F/T's port and calibration counts. The defaults match the RSI configuration of
ROS-Industrial's kuka_rsi_hw_interface (axis corrections AK in degrees relative to the
start position, `<Sen Type="ImFree">`), ABB's EGM as abb_libegm uses it and the ATI Net F/T
manual's RDT defaults. A simulated experiment does not read this section.
"""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import AfterValidator, Field

from fcctl.schema import Integer, Model, NonNegative, Positive

_XML_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*\Z")


def _xml_name(value: str) -> str:
    if not _XML_NAME.match(value):
        raise ValueError(
            f"{value!r} is not an XML element name (a letter or '_', then letters, digits, "
            "'_', '-' or '.'): give the name exactly as in the RSI configuration file"
        )
    return value


def _attribute_text(value: str) -> str:
    if not value or any(ch in value for ch in '<>&"') or not value.isprintable():
        raise ValueError(
            f"{value!r} cannot be an RSI Type attribute: give the SENTYPE of the RSI "
            'configuration file (printable, without < > & or ")'
        )
    return value


ElementName = Annotated[str, AfterValidator(_xml_name)]
Port = Annotated[Integer, Field(ge=1, le=65535)]
PacketBytes = Annotated[Integer, Field(ge=64, le=65507)]  # 65507: the largest UDP/IPv4 payload


class RsiElements(Model):
    """The XML element names of the RSI Ethernet object, as its configuration file names them.

    The robot's packet `<Rob>` carries the Cartesian actual and setpoint poses (X, Y, Z, A,
    B, C), the axis actual and setpoint positions (A1–A6), the count of late answers (D) and
    the interpolation cycle counter IPOC; fcctl's answer `<Sen>` carries the correction and
    the same IPOC. A null name: the robot's configuration does not send that element (its
    value is then absent from the parsed packet).
    """

    robot: ElementName = Field("Rob", description="root element of the robot's packet")
    sensor: ElementName = Field("Sen", description="root element of fcctl's answer")
    actual_pose: ElementName | None = Field("RIst", description="Cartesian actual pose")
    setpoint_pose: ElementName | None = Field("RSol", description="Cartesian setpoint pose")
    actual_joints: ElementName | None = Field("AIPos", description="axis actual positions")
    setpoint_joints: ElementName | None = Field("ASPos", description="axis setpoint positions")
    delay: ElementName | None = Field("Delay", description="late answers the robot counted")
    ipoc: ElementName = Field("IPOC", description="interpolation cycle counter")
    axis_correction: ElementName = Field("AK", description="axis correction A1–A6")
    cartesian_correction: ElementName = Field(
        "RKorr", description="Cartesian correction X, Y, Z, A, B, C"
    )


class RsiConfig(Model):
    """KUKA RSI's Ethernet object: the XML both sides exchange every 4 or 12 ms."""

    sensor_type: Annotated[str, AfterValidator(_attribute_text)] = Field(
        "ImFree", description="the Type attribute of <Sen>: SENTYPE of the RSI config file"
    )
    robot_type: Annotated[str, AfterValidator(_attribute_text)] = Field(
        "KUKA", description="the Type attribute of <Rob> (robot-sim sends it)"
    )
    correction: Literal["axis", "cartesian"] = Field(
        "axis", description="axis: AK (A1–A6); cartesian: RKorr (X, Y, Z, A, B, C)"
    )
    reference: Literal["absolute", "incremental"] = Field(
        "absolute",
        description="absolute: each correction is relative to the start position (RSI sums "
        "nothing); incremental: relative to the previous cycle's target (RSI sums them)",
    )
    cartesian_frame: Literal["base", "tool"] = Field(
        "base",
        description="the frame RKorr is given in, as the RSI POSCORR object's reference says: "
        "base (translation and rotation in the base frame) or tool (in the start pose's tool "
        "frame)",
    )
    length_unit: Literal["mm", "m"] = Field("mm", description="unit of X, Y, Z")
    angle_unit: Literal["deg", "rad"] = Field("deg", description="unit of A, B, C and A1–A6")
    decimals: Annotated[Integer, Field(ge=1, le=12)] = Field(
        6, description="digits after the point in the answer (fixed notation, no exponent)"
    )
    max_packet_bytes: PacketBytes = Field(
        4096,
        description="longest robot packet accepted; longer ones are dropped and counted "
        "(kuka_rsi_hw_interface's buffers hold 1024 bytes)",
    )
    elements: RsiElements = RsiElements()


class EgmConfig(Model):
    """ABB EGM: protobuf messages EgmRobot (robot → fcctl) and EgmSensor (fcctl → robot)."""

    guidance: Literal["pose", "joints"] = Field(
        "pose",
        description="what EgmSensor's planned position carries: a Cartesian pose (EGMActPose, "
        "EGMRunPose) or joints (EGMActJoint, EGMRunJoint)",
    )
    max_packet_bytes: PacketBytes = Field(
        1400, description="longest EgmRobot message accepted; longer ones are dropped and counted"
    )


class NetFtConfig(Model):
    """ATI Net F/T's Raw Data Transfer (RDT) over UDP."""

    port: Port = Field(49152, description="the sensor's RDT port (the manual's default)")
    counts_per_force: Positive | None = Field(
        None,
        description="counts per N of the sensor's calibration (cfgcpf of its netftapi2.xml "
        "page); null: not set, the Net F/T port refuses to start",
    )
    counts_per_torque: Positive | None = Field(
        None,
        description="counts per N m of the sensor's calibration (cfgcpt of its netftapi2.xml "
        "page); null: not set, the Net F/T port refuses to start",
    )
    streaming: Literal["realtime", "buffered"] = Field(
        "realtime",
        description="realtime: one record per packet (RDT command 0x0002); buffered: as many "
        "as the sensor's RDT buffer setting (0x0003)",
    )


class DriveConfig(Model):
    """Real robots' and sensors' wire formats (read by `fcctl drive` and `fcctl robot-sim`),
    and the timing of the robot's side that `fcctl drive` cannot measure."""

    round_trip: NonNegative = Field(
        0.0,
        description="network round trip between fcctl and the robot controller [s] (ping "
        "it; about 0 on loopback): half of it is taken off each packet's arrival time",
    )
    robot_delay: NonNegative = Field(
        0.0,
        description="what the robot's own chain adds before a target reaches its servo [s] "
        "(interpolation, filters: its documentation or a measurement); the targets are "
        "sampled that much later",
    )
    first_packet_timeout: Positive = Field(
        10.0,
        description="how long fcctl drive waits for the robot's first packet before it gives "
        "up [s] (start the RSI or EGM program on the robot within it)",
    )
    end_hold: Positive = Field(
        5.0,
        description="after the controller's end, the robot is ramped to a hold and held "
        "until it stops sending, at most this long [s] (end the RSI or EGM motion on the "
        "robot within it)",
    )
    robot_timeout: Positive = Field(
        0.1,
        description="a running robot that sends nothing for this long has stopped (RSI's or "
        "EGM's own timeout, an emergency stop) [s]: the drive ends as failed",
    )
    rsi: RsiConfig = RsiConfig()
    egm: EgmConfig = EgmConfig()
    netft: NetFtConfig = NetFtConfig()
