"""What one stage of a run produces: re-exported from `fcctl.signals`, where the signal table
and the `StageRecord` built from it live."""

from __future__ import annotations

from fcctl.signals import (
    COMPLETE,
    FAILED,
    INTERRUPTED,
    OPTIONAL_GROUPS,
    PHASE_APPROACH,
    PHASE_CONTACT,
    PHASE_FREE,
    PHASE_TARE,
    PLANT_RATE,
    TF_CHAIN,
    StageRecord,
)

__all__ = [
    "COMPLETE",
    "FAILED",
    "INTERRUPTED",
    "OPTIONAL_GROUPS",
    "PHASE_APPROACH",
    "PHASE_CONTACT",
    "PHASE_FREE",
    "PHASE_TARE",
    "PLANT_RATE",
    "TF_CHAIN",
    "StageRecord",
]
