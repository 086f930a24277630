"""The size of a stage log of the main experiment, against issue 12's limit of 4·10⁶ bytes.

Sizes are deterministic (the same record, the same zstd), so this is a test, not a benchmark:
a change of the writer, of zstd or of what a stage records that takes a stage over the limit
fails here. `benchmarks/bench_logs.py` prints the same sizes with the previous layout's.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from fcctl.config import load_experiment
from fcctl.experiment.runner import run_stage
from fcctl.experiment.scene import stage_scene
from fcctl.logs import write_stage

LIMIT = 4_000_000  # bytes per 12 s stage (issue 12, requirement 5)


@pytest.mark.parametrize("stage", ["none", "4.2", "4.3", "4.4"])
def test_a_stage_of_the_main_experiment_is_under_four_million_bytes(
    stage: str, tmp_path: Path
) -> None:
    config = load_experiment(None, [f"controller.stage={stage}"]).config
    assert config.task.duration == 12.0
    record = run_stage(config).record
    bag = write_stage(record, tmp_path, stage, scene=stage_scene(config, record))
    size = (bag / f"{stage}.mcap").stat().st_size
    assert size <= LIMIT, f"{size:,} bytes"
    # not by dropping messages: the scene at 100 Hz and every plant step are in it
    assert len(record.plant_time) == 12_000 and len(record.controller_time) == 1200
