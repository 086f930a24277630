"""The sweep spec: a base experiment, axes over config paths, seeds, stages and metrics.

A spec is YAML, loaded with fcctl's located loader and validated by the pydantic models below
(frozen, unknown keys forbidden); every problem is reported as `file:line:col: path: message`.

    base: ../paper/point_surface.yaml     # relative to the spec; omitted: the shipped default
    overrides: {task.duration: 6.0}       # fixed for every run, like `fcctl simulate --set`
    stages: [none, "4.2", "4.3", "4.4"]   # each point runs every stage (stage is an axis)
    axes:
      - path: contact.friction.coefficient
        range: {start: 0.02, stop: 0.3, num: 8}     # or {start, stop, step}
      - path: tool.tcp_offset.0                     # an index into a list value
        values: [0.25, 0.35, 0.45]
      - path: sensor.bias.4
        random: {low: -1.0e-4, high: 1.0e-4, count: 5, seed: 7}
    combine: grid                          # grid: every combination; zip: axes side by side
    seeds: 3                               # or [1, 5, 9]: sets the experiment `seed`
    metrics: [desired_beta_drift_mrad, desired_x_drift_mm]
    keep: metrics                          # or runs: a full run directory per run
    max_runs: 10000                        # the most runs it may have (counted before any)

Every value a spec sets must be finite (no NaN or infinity, in lists neither).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field, field_validator, model_validator

from fcctl.config.models import Stage
from fcctl.schema import Model

DottedPath = Annotated[
    str,
    Field(
        pattern=r"^[A-Za-z_][A-Za-z0-9_]*(\.([A-Za-z_][A-Za-z0-9_]*|[0-9]+))*$",
        description="dotted config path; list items by index, e.g. tool.tcp_offset.0",
    ),
]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


def _not_finite(value: Any) -> float | None:
    """The first NaN or infinity in a YAML value (in its lists and mappings too), or None."""
    if isinstance(value, float):
        return None if math.isfinite(value) else value
    items = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    return next((bad for item in items if (bad := _not_finite(item)) is not None), None)


def _finite(value: Any) -> Any:
    """A config value of a study (any YAML value), refused if a number in it is NaN or
    infinite: no run can take it, and the tables and ids are JSON."""
    bad = _not_finite(value)
    if bad is not None:
        inside = f" (it holds {bad})" if isinstance(value, list | dict) else ""
        raise ValueError(
            f"NaN and infinity are not values a run can take; give a finite number{inside}"
        )
    return value


#: A value a study sets a config path to: any YAML value without NaN or infinity in it.
FiniteValue = Annotated[Any, AfterValidator(_finite)]

#: Default of `max_runs`: a study this large is a mistake more often than a plan (a seed
#: count or a grid one digit too long), and each run is validated before any runs.
MAX_RUNS = 10_000
#: The ceiling of `max_runs`: every run's config is held in memory from validation on.
MAX_RUNS_CEILING = 1_000_000
#: `max_runs` of a study: how many runs it may have; its own ceiling keeps memory bounded.
MaxRuns = Annotated[
    int,
    Field(
        ge=1,
        le=MAX_RUNS_CEILING,
        description=f"most runs the study may have (default {MAX_RUNS}); raise it for a larger "
        "study",
    ),
]
#: The metrics a study collects (names of `fcctl.sweeps.points.available_metrics`).
MetricNames = Annotated[list[str], Field(min_length=1)]


def require_unique(values: Iterable[Any], what: str) -> None:
    """Raise ValueError naming the first of `values` listed a second time.

    Values are compared by their repr, so that lists (a whole tcp_offset) count too and 1 and
    1.0 stay apart as the YAML wrote them.
    """
    seen: set[str] = set()
    for value in values:
        key = repr(value)
        if key in seen:
            raise ValueError(f"{what} {value!r} appears more than once")
        seen.add(key)


def require_not_fixed(path: str, *overrides: Mapping[str, Any]) -> None:
    """Raise ValueError if the swept `path` is also fixed in one of the `overrides`."""
    if any(path in fixed for fixed in overrides):
        raise ValueError(f"axis path {path} is also fixed in overrides")


#: Significant digits kept of generated values: linspace/arange round-off (0.30000000000000004)
#: would otherwise show up in tables, ids and plot labels.
SIGNIFICANT_DIGITS = 12


def _clean(value: float) -> float:
    return float(f"{value:.{SIGNIFICANT_DIGITS}g}")


class RangeSpec(Model):
    """Evenly spaced values from `start` to `stop`, both included: `num` of them (linspace) or
    every `step` (the last one not beyond `stop`)."""

    start: FiniteFloat
    stop: FiniteFloat
    num: Annotated[int, Field(ge=1, le=100_000)] | None = None
    step: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _num_or_step(self) -> RangeSpec:
        if (self.num is None) == (self.step is None):
            raise ValueError("give exactly one of num (linspace) or step")
        if self.step is not None:
            if self.stop < self.start:
                raise ValueError(f"stop ({self.stop}) is below start ({self.start})")
            if (self.stop - self.start) / self.step > 100_000:
                raise ValueError("more than 100000 values; use a larger step")
        return self

    def count(self) -> int:
        """How many values the range has."""
        if self.num is not None:
            return self.num
        assert self.step is not None
        return math.floor((self.stop - self.start) / self.step * (1 + 1e-12) + 1e-9) + 1

    def values(self) -> list[float | int]:
        if self.num is not None:
            return [_clean(v) for v in np.linspace(self.start, self.stop, self.num)]
        assert self.step is not None
        values = [_clean(self.start + k * self.step) for k in range(self.count())]
        if all(float(x).is_integer() for x in (self.start, self.step)):
            return [int(v) for v in values]  # integer fields (substeps, cycles) stay integers
        return list(values)


class RandomSpec(Model):
    """`count` draws, uniform in [low, high) or log-uniform with `log`, from their own seed."""

    low: FiniteFloat
    high: FiniteFloat
    count: Annotated[int, Field(ge=1, le=100_000)]
    seed: Annotated[int, Field(ge=0)]
    log: bool = False

    @model_validator(mode="after")
    def _ordered(self) -> RandomSpec:
        if self.high <= self.low:
            raise ValueError(f"high ({self.high}) must be above low ({self.low})")
        if self.log and self.low <= 0.0:
            raise ValueError("log draws need low > 0")
        return self

    def values(self) -> list[float]:
        rng = np.random.default_rng(self.seed)
        if self.log:
            draws = np.exp(rng.uniform(np.log(self.low), np.log(self.high), self.count))
        else:
            draws = rng.uniform(self.low, self.high, self.count)
        return [_clean(v) for v in draws]


class AxisSpec(Model):
    """One swept config path and its values: a list, a range, or random draws."""

    path: DottedPath
    label: str | None = Field(None, description="axis title in plots; default: the path")
    values: Annotated[list[FiniteValue], Field(min_length=1)] | None = None
    range: RangeSpec | None = None
    random: RandomSpec | None = None

    @field_validator("path")
    @classmethod
    def _not_seed_or_stage(cls, value: str) -> str:
        if value == "seed":
            raise ValueError("sweep seeds with `seeds:`, not as an axis")
        if value == "controller.stage":
            raise ValueError("sweep compensation stages with `stages:`, not as an axis")
        return value

    @model_validator(mode="after")
    def _one_source(self) -> AxisSpec:
        given = [n for n in ("values", "range", "random") if getattr(self, n) is not None]
        if len(given) != 1:
            got = ", ".join(given) if given else "none"
            raise ValueError(f"give exactly one of values, range or random (got {got})")
        return self

    def count(self) -> int:
        """How many values the axis has (without making them)."""
        if self.values is not None:
            return len(self.values)
        if self.range is not None:
            return self.range.count()
        assert self.random is not None
        return self.random.count

    def points(self) -> list[Any]:
        """The axis values, in order."""
        if self.values is not None:
            return list(self.values)
        if self.range is not None:
            return self.range.values()
        assert self.random is not None
        return self.random.values()

    @property
    def title(self) -> str:
        return self.label or self.path


class SweepSpec(Model):
    """A parameter study: every combination of the axes, for every seed and stage."""

    name: str = "sweep"
    description: str = ""
    base: str | None = Field(
        None, description="experiment config, relative to the spec; null: the shipped default"
    )
    overrides: dict[DottedPath, FiniteValue] = Field(
        default_factory=dict, description="fixed for every run: dotted path → value"
    )
    stages: Annotated[list[Stage], Field(min_length=1)] | None = Field(
        None, description="compensation stages run at every point; null: the config's stage"
    )
    axes: list[AxisSpec] = Field(default_factory=list)
    combine: Literal["grid", "zip"] = Field(
        "grid", description="grid: every combination of the axes; zip: the i-th values together"
    )
    seeds: (
        Annotated[int, Field(ge=1)]
        | Annotated[list[Annotated[int, Field(ge=0)]], Field(min_length=1)]
        | None
    ) = Field(None, description="count N (seeds 0..N-1) or a list; null: the config's seed")
    metrics: MetricNames
    keep: Literal["metrics", "runs"] = Field(
        "metrics", description="metrics: the table only; runs: also a run directory per run"
    )
    max_runs: MaxRuns = MAX_RUNS

    def run_counts(self) -> dict[str, int]:
        """How many points the axes make, seeds and stages per point (the runs are their
        product), without making any; seeds and stages of None count 1 (the config's)."""
        sizes = [axis.count() for axis in self.axes]
        points = math.prod(sizes) if self.combine == "grid" else min(sizes, default=1)
        seeds = self.seeds if isinstance(self.seeds, int) else len(self.seeds or [0])
        return {"axes": points, "seeds": seeds, "stages": len(self.stages or ["config"])}

    @field_validator("stages", mode="before")
    @classmethod
    def _stages_as_text(cls, value: object) -> object:
        # `4.2` in YAML is a float; stages are named after the paper's sections.
        if isinstance(value, list):
            return [
                f"{v:g}" if isinstance(v, float | int) and not isinstance(v, bool) else v
                for v in value
            ]
        return value

    @model_validator(mode="after")
    def _consistent(self) -> SweepSpec:
        require_unique((a.path for a in self.axes), "axis path")
        for axis in self.axes:
            require_not_fixed(axis.path, self.overrides)
        if self.combine == "zip" and len({a.count() for a in self.axes}) > 1:
            sizes = ", ".join(f"{a.path}: {a.count()}" for a in self.axes)
            raise ValueError(f"zip needs axes of equal length ({sizes})")
        require_unique(self.metrics, "metric")
        require_unique(self.stages or (), "stage")
        require_unique(self.seeds if isinstance(self.seeds, list) else (), "seed")
        return self


def counted(count: int, what: str) -> str:
    """`1 point`, `3 points`."""
    return f"{count} {what}{'s' * (count != 1)}"
