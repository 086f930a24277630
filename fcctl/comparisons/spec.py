"""The comparison spec: named variants of an experiment, optionally over one swept axis.

A comparison answers "which of these does better, and where": each variant is a config (a
file, overrides, or both) run at every value of the axis; the summary has the table of the
chosen metrics and, for each contrast (a pair of variants), which of the two is better per
metric and axis value. YAML, validated like every fcctl input (located errors).

    name: direct_vs_predictive
    base: ../section2/pressing.yaml        # default config of the variants
    overrides: {task.duration: 4.0}        # for every run
    variants:
      - name: predictive
        overrides: {controller.type: predictive}
      - name: direct
        config: ../section2/direct.yaml    # instead of base (relative to this spec)
    axis: {path: interface.period, values: [0.002, 0.01, 0.02], scale: 1000, unit: ms}
    metrics: [force_error_rms_N, overshoot, settling_time_s, peak_normal_force_N]
    contrasts: [{name: compliant sensor, a: predictive, b: direct}]
    keep: runs                             # or metrics: no logs, no time-series figures
    figures: {time_series: [normal_force], tradeoff: [path_deviation_rms_mm, force_error_rms_N]}
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from fcctl.schema import Finite, Model
from fcctl.sweeps.spec import (
    MAX_RUNS,
    DottedPath,
    FiniteValue,
    MaxRuns,
    MetricNames,
    require_not_fixed,
    require_unique,
)

#: The signals a time-series figure can show, one panel each (fcctl.plots.time_series.SIGNALS).
Signal = Literal["normal_force", "pose_error", "modification", "tracking", "interface"]


class VariantSpec(Model):
    """One configuration being compared."""

    name: Annotated[str, Field(min_length=1, max_length=80)]
    label: str | None = Field(None, description="legend text; default: the name")
    config: str | None = Field(None, description="experiment config (relative to the spec)")
    overrides: dict[DottedPath, FiniteValue] = Field(default_factory=dict)

    @property
    def title(self) -> str:
        return self.label or self.name


class AxisSpec(Model):
    """One config path swept for every variant."""

    path: DottedPath
    label: str | None = Field(None, description="axis title in tables and figures")
    values: Annotated[list[FiniteValue], Field(min_length=1)]
    scale: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] = Field(
        1.0, description="shown values = value × scale (e.g. 1000 for ms)"
    )
    unit: str = ""

    @property
    def title(self) -> str:
        return self.label or self.path


class ContrastSpec(Model):
    """A pair of variants compared metric by metric: the smaller magnitude is better."""

    name: Annotated[str, Field(min_length=1)]
    a: str
    b: str
    metrics: MetricNames | None = Field(
        None, description="the metrics compared; default: all of the spec's"
    )


class FiguresSpec(Model):
    """What `fcctl plot` draws for the comparison."""

    time_series: list[Signal] = Field(
        default_factory=lambda: list[Signal](["normal_force"]),
        description="panels over time, one line per variant (needs keep: runs)",
    )
    time_series_at: FiniteValue | None = Field(
        None, description="axis value of the time series; default: the first value"
    )
    time_series_variants: list[str] | None = Field(
        None, description="the variants drawn in the time series; default: all"
    )
    time_window: tuple[Finite, Finite] | None = Field(
        None, description="time range of the time series [s]; default: the whole run"
    )
    tradeoff: tuple[str, str] | None = Field(
        None, description="(x metric, y metric): one point per variant and axis value"
    )


class CompareSpec(Model):
    """A comparison of variants of an experiment."""

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    base: str | None = Field(
        None, description="default config of the variants (relative to the spec); null: shipped"
    )
    overrides: dict[DottedPath, FiniteValue] = Field(default_factory=dict)
    variants: Annotated[list[VariantSpec], Field(min_length=1)]
    axis: AxisSpec | None = None
    metrics: MetricNames
    contrasts: list[ContrastSpec] = Field(default_factory=list)
    keep: Literal["metrics", "runs"] = "runs"
    figures: FiguresSpec = FiguresSpec()
    max_runs: MaxRuns = MAX_RUNS

    def run_count(self) -> int:
        """Variants × axis values: how many runs the comparison has."""
        return len(self.variants) * (len(self.axis.values) if self.axis is not None else 1)

    @model_validator(mode="after")
    def _consistent(self) -> CompareSpec:
        names = [v.name for v in self.variants]
        require_unique(names, "variant name")
        for contrast in self.contrasts:
            for side in (contrast.a, contrast.b):
                if side not in names:
                    raise ValueError(
                        f"contrast {contrast.name!r}: no variant named {side!r} "
                        f"(variants: {', '.join(names)})"
                    )
            if contrast.a == contrast.b:
                raise ValueError(f"contrast {contrast.name!r} compares a variant with itself")
            for metric in contrast.metrics or ():
                if metric not in self.metrics:
                    raise ValueError(
                        f"contrast {contrast.name!r}: metric {metric!r} is not in metrics"
                    )
        require_unique(self.metrics, "metric")
        if self.axis is not None:
            require_not_fixed(self.axis.path, self.overrides, *(v.overrides for v in self.variants))
            require_unique(self.axis.values, "axis value")
        for variant in self.figures.time_series_variants or ():
            if variant not in names:
                raise ValueError(f"figures.time_series_variants: no variant named {variant!r}")
        at = self.figures.time_series_at
        if at is not None and (self.axis is None or at not in self.axis.values):
            raise ValueError("figures.time_series_at must be one of the axis values")
        return self
