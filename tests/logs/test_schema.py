"""The signal table is the single source of what a stage bag holds."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap.reader import make_reader

from fcctl.logs import read_stage, typestore, write_stage
from fcctl.logs.topics import ALL_TOPICS, OPTIONAL_TOPICS, TOPICS, stamp_columns
from fcctl.signals import BY_NAME, OPTIONAL_GROUPS, PLANT, SIGNALS, StageRecord

from .conftest import JOINTS, random_record

ALL = frozenset(OPTIONAL_GROUPS)


def test_every_record_array_is_a_table_row() -> None:
    record = StageRecord.allocate("4.4", JOINTS, 2, 3, ALL)
    metadata = {"stage", "joint_names", "status", "message"}
    assert set(vars(record)) - metadata == set(BY_NAME)
    assert all(isinstance(v, np.ndarray) for k, v in vars(record).items() if k not in metadata)


def test_every_topic_field_written_is_a_table_row() -> None:
    """Each column of each topic's layout is a header stamp, an empty sequence or a part of
    exactly one table row of that topic; every logged row is in its topic's columns."""
    bound_signals = set()
    for topic in ALL_TOPICS:
        layout = topic.layout(typestore(), "4.4", JOINTS)
        bindings = topic.bindings(layout, len(JOINTS))
        assert bindings, topic.name
        owners: dict[str, str] = {}
        for binding in bindings:
            assert binding.signal.topic == topic.name
            bound_signals.add(binding.signal.name)
            for column, _, _ in binding.columns:
                assert column not in owners, (topic.name, column)
                owners[column] = binding.signal.name
        stamps = stamp_columns(layout)
        assert stamps, topic.name
        for column, spec in layout.columns.items():
            assert (column in owners) + (column in stamps) + (np.prod(spec.shape) == 0) == 1, (
                topic.name,
                column,
            )
        assert len({s.rate for s in topic.signals}) == 1, topic.name
        assert len({s.group for s in topic.signals}) == 1, topic.name
    logged = {s.name for s in SIGNALS if s.topic is not None}
    assert bound_signals == logged
    assert {s.topic for s in SIGNALS if s.topic} == {t.name for t in ALL_TOPICS}


def test_the_topics_follow_the_table_rates_and_groups() -> None:
    assert all(t.group is None for t in TOPICS)
    assert set(OPTIONAL_TOPICS) == set(OPTIONAL_GROUPS)
    for topic in ALL_TOPICS:
        assert topic.plant_rate == (topic.signals[0].rate == PLANT)


def test_a_bag_has_a_channel_per_topic_of_the_recorded_groups(tmp_path: Path) -> None:
    bag = write_stage(random_record(groups=ALL), tmp_path, "s")
    with (bag / "s.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    channels = sorted(summary.channels.values(), key=lambda c: c.id)
    assert [c.topic for c in channels] == [t.name for t in ALL_TOPICS]  # in connection order


def test_round_trip_gives_back_every_signal_of_every_group(tmp_path: Path) -> None:
    record = random_record(seed=2, groups=ALL)
    read = read_stage(write_stage(record, tmp_path, "s"))
    assert all(read.has(group) for group in OPTIONAL_GROUPS)
    for signal in SIGNALS:
        want, got = getattr(record, signal.name), getattr(read, signal.name)
        assert got.shape == want.shape and got.dtype == want.dtype, signal.name
        if signal.name.endswith("_time"):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=signal.name)
        elif signal.logged:
            np.testing.assert_array_equal(got, want, err_msg=signal.name, strict=True)
        else:  # not logged: unknown when read back
            assert np.isnan(got).all(), signal.name
