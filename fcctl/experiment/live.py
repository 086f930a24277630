"""`fcctl simulate --live`: each stage's messages served while it is simulated (docs/live.md).

`LiveRun` gives every stage of a run a `LiveStage`, the loop's observer
(`fcctl.experiment.runner.StageObserver`). Every `PIECE_S` of simulated time it takes the
record's rows that became final, encodes them as the log will (`fcctl.logs.writer.encode_stage`,
the scene of those rows by `stage_scene`) and sends them (`LiveServer.send`), paced: in
batches of 20 ms of log time, each when real time × speed has reached its last message
(`Pacer`). Pieces are cut where the log's decimations keep their rows (plant rows from a
multiple of `logging.plant_decimation`, /tf rows from a multiple of the scene's stride), so
that the pieces' messages are the log's. A piece is much longer than a batch because the
encoders have a fixed cost per call (~5 ms: the CDR layouts are built per call), which 20 ms
pieces would pay 50 times per simulated second.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from fcctl.config.models import ExperimentConfig
from fcctl.experiment.scene import cell_description, scene_stride, stage_scene
from fcctl.logs.live import LiveServer, Pacer, log_topics
from fcctl.logs.writer import LATCHED_TOPICS, encode_stage
from fcctl.robot.description import StageDescription
from fcctl.signals import OPTIONAL_GROUPS, StageRecord

#: Simulated time per piece encoded [s] (at least one interface cycle).
PIECE_S = 0.2


class LiveRun:
    """The observers of a run served live: `simulate(..., observe=LiveRun(...))`.

    Args:
        server: the started server.
        speed: simulated seconds per real second (> 0).
        stages: the stages the run will simulate, in order (for the status shown per stage).
        should_stop: the run's stop flag: a stopped run's last messages are not paced.
    """

    def __init__(
        self,
        server: LiveServer,
        speed: float,
        stages: Sequence[str],
        should_stop: Callable[[], object] | None = None,
    ) -> None:
        self.server = server
        self.pacer = Pacer(speed, should_stop)
        self.stages = tuple(stages)
        self._count = 0

    def __call__(self, config: ExperimentConfig) -> LiveStage:
        """The observer of the next stage, simulated with `config`."""
        self._count += 1
        stage = config.controller.stage
        label = (
            f"fcctl: stage {stage} ({self._count} of {len(self.stages)}); "
            "its simulated time starts at 0"
        )
        return LiveStage(self.server, self.pacer, config, label)


class LiveStage:
    """Serves one stage while it runs (a `StageObserver`)."""

    def __init__(
        self, server: LiveServer, pacer: Pacer, config: ExperimentConfig, label: str
    ) -> None:
        self.cycles = max(1, math.floor(PIECE_S / config.interface.period * (1.0 + 1e-9)))
        self._server, self._pacer, self._config, self._label = server, pacer, config, label
        self._decimation = config.logging.plant_decimation
        self._stride = scene_stride(config)
        self._description: StageDescription | None = None
        self._next_c = self._next_p = self._next_tf = 0  # first rows not yet sent
        self._once_sent = False  # /robot_description and /tf_static of this stage

    def recorded(self, record: StageRecord, n_c: int, n_p: int) -> None:
        """Send the rows that became final, paced."""
        if self._description is None:
            self._begin(record)
        self._send(record, n_c, n_p)

    def finished(self, record: StageRecord) -> None:
        """Send the stage's last rows (all of a stage that failed before its first cycle)."""
        if self._description is None:
            self._begin(record)
        self._send(record, len(record.controller_time), len(record.plant_time))

    def _begin(self, record: StageRecord) -> None:
        """The stage starts: its channels are advertised and its time 0 is now."""
        self._description = cell_description(self._config, object_moves=len(record.object_pose) > 0)
        groups = [group for group in OPTIONAL_GROUPS if record.has(group)]
        self._server.begin_stage(self._label, log_topics(groups))
        self._pacer.start()

    def _send(self, record: StageRecord, n_c: int, n_p: int) -> None:
        if n_c <= self._next_c and n_p <= self._next_p:
            return
        signals = record.rows(slice(self._next_c, n_c), slice(self._next_p, n_p))
        scene = stage_scene(
            self._config, record.rows(slice(0, 0), slice(self._next_tf, n_p)), self._description
        )
        encoded = encode_stage(signals, self._decimation, scene)
        if self._once_sent:
            encoded = [e for e in encoded if e.name not in LATCHED_TOPICS]
        self._once_sent = True
        self._next_c = n_c
        self._next_p = _next_multiple(n_p, self._decimation)
        self._next_tf = _next_multiple(n_p, self._stride)
        self._server.send(encoded, self._pacer)


def _next_multiple(n: int, k: int) -> int:
    """The smallest multiple of `k` ≥ `n`."""
    return -(-n // k) * k


__all__ = ["PIECE_S", "LiveRun", "LiveStage"]
