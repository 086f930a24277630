"""The 3D scene of a stage log, as a Foxglove or RViz user opens it: /robot_description,
/tf_static and /tf of real simulated runs (the CLI, as a user runs it), checked against the
URDF (parsed by Pinocchio and by yourdfpy, an independent parser), the plant's own tcp and the
logged deflection; the logs read by rosbags and by the mcap reader with its ROS 2 decoder."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from ruamel.yaml import YAML

from fcctl.logs import typestore

ROOT = Path(__file__).resolve().parents[2]
SHIPPED_URDF = ROOT / "configs" / "robots" / "kr210_r2700.urdf"
#: The exaggeration and decimation of the second run (not the defaults).
FACTOR, DECIMATION = 20.0, 3


def _simulate(out: Path, config: str, *settings: str) -> Path:
    """A stage run through the CLI; returns its bag."""
    args = [sys.executable, "-m", "fcctl", "simulate", config, "-q", "--out", str(out)]
    for setting in settings:
        args += ["--set", setting]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(args, capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    (bag,) = [p for p in out.iterdir() if (p / "metadata.yaml").is_file()]
    return bag


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The paper's point-surface run (defaults: every plant sample, exaggeration 100) and
    the conveyor (the object moves) with another factor and a plant decimation."""
    root = tmp_path_factory.mktemp("scene")
    return {
        "point_surface": _simulate(
            root / "ps", "configs/paper/point_surface.yaml", "task.duration=2.0",
            "controller.stage=4.4",
        ),
        "conveyor": _simulate(
            root / "cv", "configs/section2/conveyor.yaml", "task.duration=1.0",
            f"logging.deflection_exaggeration={FACTOR}",
            f"logging.plant_decimation={DECIMATION}",
        ),
    }  # fmt: skip


@pytest.fixture(params=["point_surface", "conveyor"])
def bag(request: pytest.FixtureRequest, runs: dict[str, Path]) -> Path:
    return runs[request.param]


def _messages(bag: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of the bag by topic, deserialized by rosbags: (log time [ns], message)."""
    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([bag], default_typestore=typestore()) as reader:
        for connection, stamp, raw in reader.messages():
            message = reader.deserialize(raw, connection.msgtype)
            out.setdefault(connection.topic, []).append((stamp, message))
    return out


def _se3(transform: Any) -> pin.SE3:
    t, r = transform.translation, transform.rotation
    return pin.XYZQUATToSE3(np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w]))


def _pose_se3(pose: Any) -> pin.SE3:
    p, q = pose.position, pose.orientation
    return pin.XYZQUATToSE3(np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w]))


def _stamp(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _trees(messages: dict[str, list[tuple[int, Any]]]) -> Iterator[tuple[int, dict]]:
    """(stamp, {child: (parent, ᵖT_c)}) per /tf message, with the /tf_static transforms."""
    ((_, static),) = messages["/tf_static"]
    fixed = {t.child_frame_id: (t.header.frame_id, _se3(t.transform)) for t in static.transforms}
    for stamp, message in messages["/tf"]:
        tree = dict(fixed)
        for t in message.transforms:
            assert _stamp(t.header) == stamp  # every transform stamped with the log time
            assert t.child_frame_id not in tree, f"{t.child_frame_id} has two parents"
            tree[t.child_frame_id] = (t.header.frame_id, _se3(t.transform))
        yield stamp, tree


def _in_world(tree: dict, frame: str) -> pin.SE3:
    """ʷT_frame through the tree; fails on a frame that does not reach world."""
    T, seen = pin.SE3.Identity(), []
    while frame != "world":
        assert frame in tree, f"{frame} does not reach world (via {seen})"
        assert frame not in seen, f"a cycle through {frame}"
        seen.append(frame)
        parent, X = tree[frame]
        T, frame = X * T, parent
    return T


def _config(bag: Path) -> dict:
    return YAML(typ="safe").load((bag.parent / "config.yaml").read_text())


def _links(urdf: str) -> set[str]:
    return {link.get("name", "") for link in ET.fromstring(urdf).findall("link")}


# -- requirement: every frame reachable from world at every stamp --------------------------


def test_every_tf_frame_reaches_world_at_every_stamp_at_100_hz_or_more(bag: Path) -> None:
    messages = _messages(bag)
    ((_, description),) = messages["/robot_description"]
    links = _links(description.data)
    stamps = []
    for stamp, tree in _trees(messages):
        frames = set(tree) | {parent for parent, _ in tree.values()}
        assert frames == links  # the URDF's links are the TF frames, no more, no less
        for frame in frames:
            _in_world(tree, frame)
        stamps.append(stamp)
    assert len(stamps) > 50
    assert np.diff(stamps).max() <= 10_000_000  # ≥ 100 Hz
    # The moving transforms only on /tf, the fixed ones only once on /tf_static.
    moving = {t.child_frame_id for t in messages["/tf"][0][1].transforms}
    assert moving >= {"link_1", "link_6", "sensor_moving", "sensor_moving_exaggerated"}
    ((_, static),) = messages["/tf_static"]
    assert {t.child_frame_id for t in static.transforms} >= {"base", "flange", "sensor", "tcp"}
    assert ("object" in moving) == (bag.parent.name == "cv")  # the conveyor's object moves


def test_once_only_topics_are_offered_transient_local(bag: Path) -> None:
    metadata = YAML(typ="safe").load((bag / "metadata.yaml").read_text())
    topics = {
        t["topic_metadata"]["name"]: t
        for t in metadata["rosbag2_bagfile_information"]["topics_with_message_count"]
    }
    for name in ("/robot_description", "/tf_static"):
        assert topics[name]["message_count"] == 1
        (qos,) = topics[name]["topic_metadata"]["offered_qos_profiles"]
        assert qos["durability"] == "transient_local" and qos["reliability"] == "reliable"
    (qos,) = topics["/tf"]["topic_metadata"]["offered_qos_profiles"]
    assert qos["durability"] == "volatile" and qos["reliability"] == "reliable"


# -- requirement: the URDF, parsed by Pinocchio and an independent parser, with visuals -----


def _check_with_yourdfpy(path: Path) -> yourdfpy.URDF:
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert robot.validate()
    for name, link in robot.link_map.items():
        assert link.visuals, f"link {name} has no visual"
        for visual in link.visuals:
            geometry = visual.geometry
            assert geometry.box or geometry.cylinder or geometry.sphere, name
    return robot


def _root(robot: yourdfpy.URDF) -> str:
    """The root link as yourdfpy parsed the joints: the one link no joint is the child of."""
    children = {joint.child for joint in robot.robot.joints}
    (root,) = [link.name for link in robot.robot.links if link.name not in children]
    return root


def test_shipped_urdf_has_visuals_for_every_link_and_its_root_is_the_tf_base() -> None:
    robot = _check_with_yourdfpy(SHIPPED_URDF)
    assert _root(robot) == "base"
    model = pin.buildModelFromUrdf(str(SHIPPED_URDF))
    assert list(model.names)[1:] == ["a1", "a2", "a3", "a4", "a5", "a6"]
    assert {f.name for f in model.frames} >= {"base", "link_1", "link_6", "flange"}


def test_the_visuals_change_nothing_of_pinocchios_model() -> None:
    tree = ET.parse(SHIPPED_URDF).getroot()
    for link in tree.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    bare = pin.buildModelFromXML(ET.tostring(tree, encoding="unicode"))
    shipped = pin.buildModelFromUrdf(str(SHIPPED_URDF))
    assert list(bare.names) == list(shipped.names)
    for a, b in zip(bare.jointPlacements, shipped.jointPlacements, strict=True):
        assert np.array_equal(a.homogeneous, b.homogeneous)
    for a, b in zip(bare.inertias, shipped.inertias, strict=True):
        assert np.array_equal(a.matrix(), b.matrix())
    assert [f.name for f in bare.frames] == [f.name for f in shipped.frames]


def test_robot_description_parses_and_has_visuals_for_every_link(bag: Path, tmp_path: Path) -> None:
    ((_, description),) = _messages(bag)["/robot_description"]
    path = tmp_path / "cell.urdf"
    path.write_text(description.data)
    robot = _check_with_yourdfpy(path)
    assert _root(robot) == "world"
    assert {"tcp", "tcp_real", "sensor_moving_exaggerated", "object"} <= set(robot.link_map)
    model = pin.buildModelFromXML(description.data)  # floating joints: free-flyers
    assert {"a1", "a6", "sensor_deflection"} <= set(model.names)


# -- requirement: the real tcp in TF is the plant's tcp; the exaggerated copy ----------------


def test_tcp_real_in_tf_is_the_logged_tcp_pose(bag: Path) -> None:
    messages = _messages(bag)
    tcp = {stamp: _pose_se3(m.pose) for stamp, m in messages["/fcctl/tcp_pose"]}
    actual = {stamp: _pose_se3(m.pose) for stamp, m in messages["/fcctl/actual_pose"]}
    compared = 0
    for stamp, tree in _trees(messages):
        error = pin.log6(tcp[stamp].inverse() * _in_world(tree, "tcp_real")).vector
        assert np.abs(error).max() < 1e-9
        if stamp in actual:  # the nominal tcp: forward kinematics of the same joints
            nominal = pin.log6(actual[stamp].inverse() * _in_world(tree, "tcp")).vector
            assert np.abs(nominal).max() < 1e-9
            compared += 1
    assert compared > 10


def test_exaggerated_frame_is_the_deflection_twist_times_the_factor(bag: Path) -> None:
    messages = _messages(bag)
    config = _config(bag)
    factor = config["logging"]["deflection_exaggeration"]
    assert factor == (FACTOR if bag.parent.name == "cv" else 100.0)
    sensor = config["sensor"]
    bound = 6 * np.array(sensor["noise_std"]) + np.array(sensor["quantization"])
    measured = {stamp: _se3(m.transform) for stamp, m in messages["/fcctl/sensor/deflection"]}
    compared, tilt = 0, 0.0
    for stamp, tree in _trees(messages):
        deflection = tree["sensor_moving"][1]
        expected = pin.exp6(factor * pin.log6(deflection))
        error = pin.log6(expected.inverse() * tree["sensor_moving_exaggerated"][1]).vector
        assert np.abs(error).max() < 1e-9
        tilt = max(
            tilt, float(np.linalg.norm(pin.log3(tree["sensor_moving_exaggerated"][1].rotation)))
        )
        if stamp in measured:  # the log's deflection: the reading of the same deflection
            reading = measured[stamp]
            position = np.abs(reading.translation - deflection.translation)
            angle = np.abs(pin.log3(reading.rotation.T @ deflection.rotation))
            assert np.all(np.r_[position, angle] <= bound)
            compared += 1
    assert compared > 10
    assert tilt > 0.005  # the ~1 mrad tilt of the push (c_β d_x f) shows, 100 times


# -- requirement: readable by rosbags and by the mcap reader's ROS 2 decoder ----------------


def test_log_is_readable_by_rosbags_and_by_mcap_with_its_ros2_decoder(bag: Path) -> None:
    by_rosbags = {topic: len(m) for topic, m in _messages(bag).items()}
    by_mcap: dict[str, int] = {}
    (mcap,) = bag.glob("*.mcap")
    with mcap.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            by_mcap[channel.topic] = by_mcap.get(channel.topic, 0) + 1
            if channel.topic == "/tf":
                stamp = decoded.transforms[0].header.stamp
                assert stamp.sec * 1_000_000_000 + stamp.nanosec == message.log_time
            if channel.topic == "/robot_description":
                assert decoded.data.startswith("<?xml")
    assert by_mcap == by_rosbags
    assert {"/tf", "/tf_static", "/robot_description", "/fcctl/tcp_pose"} <= set(by_mcap)


def test_a_recovered_log_keeps_the_scene_and_its_qos(runs: dict[str, Path], tmp_path: Path) -> None:
    """A writer killed before its last chunk: the recovered bag still has the URDF and the
    fixed transforms (written first), offered transient-local as the writer offered them."""
    from rosbags.rosbag2 import Reader

    from fcctl.logs.recovery import partial_logs, recover_bag

    whole = runs["point_surface"]
    staging = tmp_path / "4.4.k1ll3d_x.partial"
    (staging / "4.4").mkdir(parents=True)
    data = (whole / "4.4.mcap").read_bytes()
    (staging / "4.4" / "4.4.mcap").write_bytes(data[: len(data) * 4 // 5])  # in the 2nd chunk
    (partial,) = partial_logs(tmp_path)
    recovered = recover_bag(partial, tmp_path, "4.4.killed", stage="4.4", message="killed")
    assert recovered.path is not None
    assert recovered.messages["/robot_description"] == recovered.messages["/tf_static"] == 1
    assert 0 < recovered.messages["/tf"] < len(_messages(whole)["/tf"])
    with Reader(whole) as a, Reader(recovered.path) as b:
        assert {c.topic: c.ext for c in a.connections} == {c.topic: c.ext for c in b.connections}
