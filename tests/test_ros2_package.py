"""The ROS 2 message package ros2/fcctl_msgs and the ROS 2 side of the logs' metadata.

colcon and ROS 2 are not installed where these tests run, so the package is not built here;
what a build and `ros2 bag` depend on is checked instead: package.xml by the ROS tools' own
parser and validator (catkin_pkg, package format 3) and the rules of a rosidl interface
package, CMakeLists.txt generating exactly the msg files, each msg the same file fcctl ships
and parsing to the types fcctl registers, a log's types under the package's name, and the QoS
profiles and ros_distro of metadata.yaml as a bag reader parses them back.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package
from mcap.reader import make_reader
from rosbags.interfaces import QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_types_from_msg
from ruamel.yaml import YAML

from fcctl.logs import typestore, write_stage
from fcctl.logs.types import FCCTL_TYPES
from fcctl.signals import OPTIONAL_GROUPS
from tests.logs.conftest import random_record

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "ros2" / "fcctl_msgs"
SHIPPED = ROOT / "fcctl" / "logs" / "msg"


def msg_names(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.glob("*.msg"))


def test_the_package_msg_files_are_the_ones_fcctl_ships_byte_for_byte() -> None:
    assert msg_names(PACKAGE / "msg") == msg_names(SHIPPED), (
        "ros2/fcctl_msgs/msg/ must hold exactly the files of fcctl/logs/msg/: copy a new or "
        "changed message there and list it in ros2/fcctl_msgs/CMakeLists.txt"
    )
    for name in msg_names(SHIPPED):
        assert (PACKAGE / "msg" / name).read_bytes() == (SHIPPED / name).read_bytes(), (
            f"ros2/fcctl_msgs/msg/{name} differs from fcctl/logs/msg/{name}: copy it over"
        )


def test_package_xml_is_a_valid_format_3_interface_package() -> None:
    package = parse_package(str(PACKAGE / "package.xml"))
    package.validate()  # catkin_pkg's rules: name, version, maintainers, licenses, deps
    assert package.package_format == 3
    assert package.name == "fcctl_msgs" == PACKAGE.name
    assert re.fullmatch(r"\d+\.\d+\.\d+", package.version)
    assert package.maintainers and package.maintainers[0].email
    assert package.licenses == ["MIT"]
    assert next(d.name for d in package.buildtool_depends) == "ament_cmake"
    assert "rosidl_default_generators" in {d.name for d in package.build_depends}
    assert "rosidl_default_runtime" in {d.name for d in package.exec_depends}
    assert [g.name for g in package.member_of_groups] == ["rosidl_interface_packages"]
    assert any(e.tagname == "build_type" and e.content == "ament_cmake" for e in package.exports)
    # Every package a message refers to is a dependency at build and at run time.
    used = referenced_packages()
    assert used <= {d.name for d in package.build_depends}
    assert used <= {d.name for d in package.exec_depends}


def test_package_xml_names_the_format_3_schema() -> None:
    text = (PACKAGE / "package.xml").read_text(encoding="utf-8")
    assert "package_format3.xsd" in text
    assert ET.fromstring(text.split("?>", 2)[-1]).attrib == {"format": "3"}


def referenced_packages() -> set[str]:
    """Packages of the message types the msg files use (``std_msgs/Header`` → std_msgs)."""
    used = set()
    for name in msg_names(PACKAGE / "msg"):
        for line in (PACKAGE / "msg" / name).read_text(encoding="utf-8").splitlines():
            if match := re.match(r"\s*([a-z_][a-z0-9_]*)/[A-Z]\w*", line):
                used.add(match.group(1))
    return used


def test_cmakelists_generates_every_msg_file_with_its_dependencies() -> None:
    text = (PACKAGE / "CMakeLists.txt").read_text(encoding="utf-8")
    assert re.search(r"^project\(fcctl_msgs\)", text, re.M)
    call = re.search(r"rosidl_generate_interfaces\(\$\{PROJECT_NAME\}(.*?)\)", text, re.S)
    assert call is not None
    listed = re.findall(r'"msg/([^"]+)"', call.group(1))
    assert sorted(listed) == msg_names(PACKAGE / "msg")
    dependencies = set(call.group(1).split("DEPENDENCIES", 1)[1].split())
    assert dependencies == referenced_packages()
    for package in ("ament_cmake", "rosidl_default_generators", *sorted(dependencies)):
        assert f"find_package({package} REQUIRED)" in text
    assert "ament_package()" in text


@pytest.mark.parametrize("msgtype", FCCTL_TYPES)
def test_each_msg_parses_to_the_type_fcctl_registers(msgtype: str) -> None:
    package, _, name = msgtype.split("/")
    assert package == "fcctl_msgs"
    text = (PACKAGE / "msg" / f"{name}.msg").read_text(encoding="utf-8")
    parsed = get_types_from_msg(text, msgtype)
    assert set(parsed) == {msgtype}
    assert parsed[msgtype] == typestore().fielddefs[msgtype]


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    """A log of every topic fcctl writes, the optional groups included."""
    return write_stage(random_record(groups=frozenset(OPTIONAL_GROUPS)), tmp_path, "4.3")


def test_a_log_declares_its_custom_types_under_the_package_name(bag: Path) -> None:
    with Reader(bag) as reader:
        custom = {c.msgtype for c in reader.connections if c.msgtype.startswith("fcctl")}
    names = {f"fcctl_msgs/msg/{n.removesuffix('.msg')}" for n in msg_names(PACKAGE / "msg")}
    assert custom == names  # every message of the package is used, under its name


def test_metadata_has_the_qos_profiles_and_ros_distro_a_bag_reader_parses_back(bag: Path) -> None:
    metadata = YAML(typ="safe").load((bag / "metadata.yaml").read_text(encoding="utf-8"))
    info = metadata["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["ros_distro"] == "jazzy"  # the bag format (version 9) is Jazzy's
    with Reader(bag) as reader:  # what `ros2 bag info` shows, as rosbags parses it
        assert reader.connections
        for connection in reader.connections:
            (qos,) = connection.ext.offered_qos_profiles
            assert qos.reliability == QosReliability.RELIABLE
            assert qos.durability == QosDurability.VOLATILE  # no latched topic in this log
            assert qos.liveliness_lease_duration.sec > 0
    with (bag / "4.3.mcap").open("rb") as f:  # the MCAP channels carry the same profiles
        channels = make_reader(f).get_summary().channels.values()
        for channel in channels:
            (qos,) = parse_qos(channel.metadata["offered_qos_profiles"])
            assert qos.reliability == QosReliability.RELIABLE


def test_latched_topics_are_offered_transient_local() -> None:
    from fcctl.logs.writer import offered_qos

    for topic in ("/tf_static", "/robot_description"):
        (qos,) = offered_qos(topic)
        assert qos.durability == QosDurability.TRANSIENT_LOCAL
    (qos,) = offered_qos("/tf")
    assert qos.durability == QosDurability.VOLATILE
