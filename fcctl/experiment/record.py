"""What one stage of a run produces: re-exported from `fcctl.signals`, where the signal table
and the `StageRecord` built from it live."""

from __future__ import annotations

from fcctl.signals import (
    COMPLETE,
    FAILED,
    INTERRUPTED,
    OPTIONAL_GROUPS,
    PLANT_RATE,
    TF_CHAIN,
    StageRecord,
)

__all__ = [
    "COMPLETE",
    "FAILED",
    "INTERRUPTED",
    "OPTIONAL_GROUPS",
    "PLANT_RATE",
    "TF_CHAIN",
    "StageRecord",
]
