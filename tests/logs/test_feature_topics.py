"""The §2 topics: written only when their group was recorded, read back exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from fcctl.logs import TOPICS, LogError, read_stage, write_stage
from fcctl.logs.topics import OPTIONAL_TOPICS
from fcctl.logs.types import IMPEDANCE_STATE, INTERFACE_STATE, OBJECT_TRACKING
from fcctl.signals import OPTIONAL_GROUPS

from .conftest import random_record
from .test_bag import assert_same_record

ALL = frozenset(OPTIONAL_GROUPS)


def _topics(bag: Path) -> dict[str, int]:
    with AnyReader([bag]) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


@pytest.mark.parametrize("groups", [ALL, *(frozenset({g}) for g in OPTIONAL_GROUPS)])
def test_round_trip_of_the_optional_groups(groups: frozenset[str], tmp_path: Path) -> None:
    record = random_record(seed=11, groups=groups)
    bag = write_stage(record, tmp_path, "s", plant_decimation=3)
    assert_same_record(read_stage(bag), record, plant_decimation=3)
    expected = {t.name for t in TOPICS} | {t.name for g in groups for t in OPTIONAL_TOPICS[g]}
    counts = _topics(bag)
    assert set(counts) == expected
    n_c, n_p = len(record.controller_time), -(-len(record.plant_time) // 3)
    for group in groups:
        for topic in OPTIONAL_TOPICS[group]:
            assert counts[topic.name] == (n_p if topic.plant_rate else n_c), topic.name


def test_a_record_without_the_groups_has_none_of_their_topics(tmp_path: Path) -> None:
    bag = write_stage(random_record(), tmp_path, "s")
    assert set(_topics(bag)) == {t.name for t in TOPICS}


def test_the_new_messages_are_self_describing(tmp_path: Path) -> None:
    """A plain MCAP reader sees the ros2msg schemas of the §2 messages with their constants."""
    bag = write_stage(random_record(groups=ALL), tmp_path, "s")
    with (bag / "s.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    schemas = {s.name: s.data for s in summary.schemas.values()}
    assert b"uint8 PACKET_LOST=1" in schemas[INTERFACE_STATE]
    assert b"float64[6] explicit_modification" in schemas[IMPEDANCE_STATE]
    assert b"geometry_msgs/Vector3 estimated_velocity" in schemas[OBJECT_TRACKING]
    with AnyReader([bag]) as reader:  # no fcctl typestore: decoded from the schema
        (connection,) = [c for c in reader.connections if c.topic == "/fcctl/interface/state"]
        first = next(reader.messages(connections=[connection]))
        state = reader.deserialize(first[2], INTERFACE_STATE)
    assert state.PACKET_LATE == 2


def test_a_malformed_group_is_refused_naming_the_field(tmp_path: Path) -> None:
    record = random_record(groups=frozenset({"interface"}))
    record.segment_age = record.segment_age[:-1]
    with pytest.raises(LogError) as error:
        write_stage(record, tmp_path, "s")
    assert str(error.value) == (
        "StageRecord.segment_age (interface) has 119 rows but controller_time has 120 "
        "(controller rate)"
    )
    record = random_record(groups=frozenset({"interface"}))
    record.starved = record.starved.astype(float)
    with pytest.raises(LogError, match=r"StageRecord\.starved must be bool"):
        write_stage(record, tmp_path, "s")
    assert list(tmp_path.iterdir()) == []


def test_a_run_with_the_optional_features_logs_their_topics(tmp_path: Path) -> None:
    """A simulated run with lost packets, a tracked moving object and impedance: the topics
    are there and read back as recorded (every optional group but fcctl drive's timing,
    which tests/experiment/test_drive.py reads back)."""
    from fcctl.config import load_experiment
    from fcctl.experiment.run_dir import simulate

    configs = Path(__file__).resolve().parents[2] / "configs" / "section2"
    loaded = load_experiment(
        configs / "conveyor.yaml",
        [
            "task.duration=1.0",
            "interface.packets.lost=[30, 31]",
            "controller.impedance.enabled=true",
            "controller.force_feedforward=true",
        ],
    )
    result = simulate(loaded, tmp_path / "run", ["none"])
    record = result.outcomes["none"].record
    back = read_stage(tmp_path / "run" / "none")
    for group in OPTIONAL_GROUPS.keys() - {"drive"}:
        assert record.has(group) and back.has(group), group
        for name in OPTIONAL_GROUPS[group]:
            np.testing.assert_array_equal(getattr(back, name), getattr(record, name), name)
    assert list(np.flatnonzero(back.packet_status == 1)) == [30, 31]
