"""The names of the files in a run directory (docs/design.md §5).

Apart from `fcctl.experiment.run_dir`, which writes them, so that what only reads a run
directory (`fcctl plot`, `fcctl recover`) knows the names without importing the simulation
(the config models, Pinocchio, the runner): about 0.3 s of a `fcctl plot` process.
"""

from __future__ import annotations

#: Status and per-stage metrics of a run (JSON), rewritten after every stage.
SUMMARY = "summary.json"
#: The fully resolved config of a run (YAML, every default written out).
CONFIG = "config.yaml"
