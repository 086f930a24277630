"""The signal table and the record built from it: allocation, access, recording a cycle."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from fcctl.signals import (
    BY_NAME,
    CONTROLLER,
    JOINTS,
    OPTIONAL_GROUPS,
    PLANT,
    PLANT_RATE,
    SIGNALS,
    TIME,
    CycleRecorder,
    StageRecord,
)
from fcctl.status import FAILED

NAMES = ("a1", "a2", "a3")
ALL = frozenset(OPTIONAL_GROUPS)


def test_the_table_has_one_row_per_name_and_well_formed_rows() -> None:
    assert len(BY_NAME) == len(SIGNALS)
    for signal in SIGNALS:
        assert signal.rate in (CONTROLLER, PLANT), signal.name
        assert all(isinstance(n, int) or n == JOINTS for n in signal.shape), signal.name
        assert (signal.topic is None) == (signal.field is None), signal.name
        assert signal.source is None or signal.rate == CONTROLLER, signal.name
        assert signal.codes is None or signal.dtype.kind in "iu", signal.name
    assert {s.name for s in SIGNALS if s.rate == PLANT} == PLANT_RATE
    assert list(OPTIONAL_GROUPS) == [
        "interface", "object", "tracking", "impedance", "feedforward", "drive"
    ]  # fmt: skip
    assert set(TIME.values()) <= set(BY_NAME)


def test_allocate_gives_every_signal_its_rows_shape_and_dtype() -> None:
    record = StageRecord.allocate("4.4", NAMES, 12, 120, {"tracking", "feedforward"})
    arrays = record.arrays()
    assert list(arrays) == [s.name for s in SIGNALS]
    for signal in SIGNALS:
        recorded = signal.group is None or signal.group in {"tracking", "feedforward"}
        rows = (120 if signal.rate == PLANT else 12) if recorded else 0
        expected = (rows, *(len(NAMES) if n == JOINTS else n for n in signal.shape))
        assert arrays[signal.name].shape == expected, signal.name
        assert arrays[signal.name].dtype == signal.dtype, signal.name
        assert getattr(record, signal.name) is arrays[signal.name]
    assert [g for g in OPTIONAL_GROUPS if record.has(g)] == ["tracking", "feedforward"]
    with pytest.raises(ValueError, match=r"unknown record groups \['vision'\]"):
        StageRecord.allocate("4.4", NAMES, 1, 1, {"vision"})


def test_the_constructor_takes_arrays_by_name_and_defaults_the_others_to_no_rows() -> None:
    delta = np.arange(3.0)
    record = StageRecord("none", NAMES, delta=delta)
    assert record.delta is delta
    assert (record.status, record.message) == ("complete", "")
    assert record.joint_position.shape == (0, 3)
    assert record.saturated.dtype == np.bool_
    with pytest.raises(TypeError, match="StageRecord has no signal bogus"):
        StageRecord("none", NAMES, bogus=delta)


def test_unknown_attributes_are_refused_instead_of_silently_created() -> None:
    record = StageRecord("none", NAMES)
    record.delta = np.ones(2)  # a signal: fine
    record.status, record.message = FAILED, "diverged"
    with pytest.raises(AttributeError, match="'dleta'"):
        record.dleta = np.ones(2)
    with pytest.raises(AttributeError, match="'dleta'"):
        _ = record.dleta


def test_truncated_keeps_the_first_samples_of_each_rate_and_the_metadata() -> None:
    record = StageRecord.allocate("4.2", NAMES, 10, 100, ALL)
    record.plant_time[:] = np.arange(100)
    record.controller_time[:] = np.arange(10)
    record.status = FAILED
    short = record.truncated(4, 40)
    assert short.status == FAILED and short.stage == "4.2" and short.joint_names == NAMES
    for signal in SIGNALS:
        assert len(getattr(short, signal.name)) == (40 if signal.rate == PLANT else 4)
    np.testing.assert_array_equal(short.plant_time, np.arange(40))
    assert "n_c=4, n_p=40" in repr(short)


def _cycle(detection: object, modification: object) -> SimpleNamespace:
    return SimpleNamespace(
        time=0.25,
        reference_pose="R",
        desired_pose="D",
        actual_pose="A",
        measured_wrench_tcp=np.arange(6.0),
        desired_wrench_tcp=-np.arange(6.0),
        phase=3,
        measured_rotation_tcp=np.ones(3),
        detection=detection,
        explicit_modification=modification,
        modification=modification,
        nominal_wrench_tcp=None,
    )


def _values(cycle: SimpleNamespace) -> dict[str, object]:
    return {
        "cycle": cycle,
        "saturated": np.array([True, False, False, False, False, True]),
        "contact_detected": True,
        "robot": SimpleNamespace(active=None, tau_contact=np.full(3, 2.0)),
    }


def test_a_cycle_is_recorded_from_the_sources_the_table_names() -> None:
    record = StageRecord.allocate("4.4", NAMES, 3, 30, {"impedance", "feedforward"})
    poses = {"R": np.full(7, 1.0), "D": np.full(7, 2.0), "A": np.full(7, 3.0)}
    recorder = record.cycle_recorder({"pose": poses.__getitem__})
    assert recorder.keys == {"cycle", "saturated", "contact_detected", "robot"}
    detection = SimpleNamespace(
        delta=0.75,
        phi0=np.full(3, 0.5),
        condition_torque=0.5,
        condition_orientation=1.0,
        object_rotation=np.zeros(3),
        object_rotation_std=1e-3,
    )
    recorder.put(1, _values(_cycle(detection, np.full(6, 4.0))))
    recorder.put(2, _values(_cycle(None, None)))  # no detection, no adaptation: skipped
    assert record.controller_time.tolist() == [0.0, 0.25, 0.25]
    np.testing.assert_array_equal(record.desired_pose[1:], np.full((2, 7), 2.0))
    np.testing.assert_array_equal(record.measured_wrench_tcp[1], np.arange(6.0))
    assert record.phase.tolist() == [0, 3, 3]
    assert record.contact_detected.tolist() == [False, True, True]
    assert record.saturated[1].tolist() == [True, False, False, False, False, True]
    assert record.delta.tolist() == [0.0, 0.75, 0.0]
    assert record.object_rotation_std.tolist() == [0.0, 1e-3, 0.0]
    np.testing.assert_array_equal(record.explicit_modification[1:, 0], [4.0, 0.0])
    np.testing.assert_array_equal(record.impedance_modification[1:, 0], [4.0, 0.0])
    assert not record.nominal_wrench_tcp.any()  # None in every cycle
    assert not record.feedforward_wrench.any()  # no active segment
    np.testing.assert_array_equal(record.feedforward_torque[1:], np.full((2, 3), 2.0))
    assert not record.measured_deflection.any()  # not from a source: the runner converts it
    assert "array_delta[index] = item" in recorder.source


def test_a_recorder_needs_the_conversions_its_signals_name() -> None:
    record = StageRecord.allocate("none", NAMES, 2, 2)
    with pytest.raises(ValueError, match=r"reference_pose: no conversion 'pose' given"):
        CycleRecorder(record)


def test_the_signal_module_imports_nothing_of_fcctl_but_the_status_values() -> None:
    script = (
        "import sys, fcctl.signals;print(sorted(m for m in sys.modules if m.startswith('fcctl')))"
    )
    output = subprocess.run(
        [sys.executable, "-c", script], check=True, capture_output=True, text=True
    ).stdout
    assert output.strip() == "['fcctl', 'fcctl.signals', 'fcctl.status']"


def test_a_record_pickles_and_copies_with_its_arrays() -> None:
    """Sweep workers send records between processes."""
    record = StageRecord.allocate("4.4", NAMES, 3, 4, {"object"})
    record.object_pose[:] = 1.0
    for copied in (pickle.loads(pickle.dumps(record)), copy.deepcopy(record)):
        assert copied.has("object") and not copied.has("tracking")
        np.testing.assert_array_equal(copied.object_pose, record.object_pose)
        assert copied.joint_names == NAMES
