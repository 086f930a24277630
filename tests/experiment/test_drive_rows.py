"""The answering process's per-packet rows: what does not fit in the record is counted and
reported in summary.json's drive block, never dropped without a word."""

from __future__ import annotations

import numpy as np

from fcctl.config import load_experiment
from fcctl.drivers.supervisor import FOLLOWING
from fcctl.experiment.answerer import Rows
from fcctl.experiment.drive import drive_timing


def test_answered_packets_beyond_the_records_room_are_counted_not_recorded() -> None:
    rows = Rows(2, joints=6)
    q = np.zeros(6)
    for k in range(5):
        rows.add(0.004 * k, 0.001, 0.004 * k + 0.004, FOLLOWING, q, q, None)
    arrays = rows.arrays()
    assert len(arrays["arrival"]) == 2 and rows.not_kept == 3
    assert arrays["arrival"].tolist() == [0.0, 0.004]  # the first two, in order
    config = load_experiment(None, []).config
    report = {"robot_cycle": 0.004, "not_recorded": rows.not_kept}
    timing = drive_timing(config, arrays, report, np.zeros(1), np.zeros(1))
    assert timing["packets_answered"] == 2
    assert timing["packets_not_recorded"] == 3
