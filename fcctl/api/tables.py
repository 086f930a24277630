"""A stage's signals as named arrays with their time, and tables for pandas.

A `Series` is one logged signal of a stage (a row of `fcctl.signals.SIGNALS`): its values, the
time of each sample [s] and what the values are (unit, frame, the names of their components).
`Signals` maps the names to the series of one stage. `to_pandas` makes a DataFrame indexed by
time with one column per component, named with its unit (`desired_pose.x [m]`); pandas is not a
dependency of fcctl and is imported only there.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from fcctl.signals import CONTROLLER, JOINTS, PLANT, SIGNALS, TIME, Signal

if TYPE_CHECKING:
    import pandas

    from fcctl.signals import StageRecord

#: The components of a pose, a wrench, a 6-vector of deflections and a 3-vector, in order.
POSE = ("x", "y", "z", "qx", "qy", "qz", "qw")
WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
AXES6 = ("x", "y", "z", "alpha", "beta", "gamma")
XYZ = ("x", "y", "z")

#: Index name of the tables: the time of the samples.
TIME_COLUMN = "time [s]"


def require_pandas() -> Any:
    """The pandas module, or a clear error: pandas is optional for fcctl."""
    try:
        import pandas
    except ImportError:
        raise ModuleNotFoundError(
            "to_pandas() needs pandas, which fcctl does not install: pip install pandas",
            name="pandas",
        ) from None
    return pandas


def components(signal: Signal, joint_names: Sequence[str]) -> tuple[tuple[str, str], ...]:
    """(name, unit) of each component of a signal's sample, in the order of its flattened
    values; a scalar signal has one component named "".

    Poses are (x, y, z [m], qx, qy, qz, qw); wrenches (fx, fy, fz [N], mx, my, mz [N m]);
    6-vectors of displacements (x, y, z [m], alpha, beta, gamma [rad]); joint arrays one
    component per joint.
    """
    shape = signal.sample_shape(len(joint_names))
    unit = signal.unit
    if shape == ():
        return (("", unit),)
    if signal.shape == (JOINTS,):
        return tuple((name, unit) for name in joint_names)
    if shape == (7,):
        return _pose(unit)
    if shape == (6,):
        if unit == "N, N m":
            return tuple(zip(WRENCH, ("N",) * 3 + ("N m",) * 3, strict=True))
        if unit == "m, rad":
            return tuple(zip(AXES6, ("m",) * 3 + ("rad",) * 3, strict=True))
        return tuple((name, unit) for name in AXES6)
    if shape == (3,):
        return tuple((name, unit) for name in XYZ)
    count = int(np.prod(shape))
    return tuple((str(k), unit) for k in range(count))


def _pose(unit: str) -> tuple[tuple[str, str], ...]:
    return tuple((name, unit if k < 3 else "") for k, name in enumerate(POSE))


def _log_time(seconds: np.ndarray) -> np.ndarray:
    """Times [s] as a log stores them, whole nanoseconds (`fcctl.logs.writer`) read back."""
    return np.rint(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64) / 1e9


def column_name(signal: str, component: str, unit: str) -> str:
    """A table column: `desired_pose.x [m]`, `delta`, `joint_position.a1 [rad]`."""
    name = f"{signal}.{component}" if component else signal
    return f"{name} [{unit}]" if unit else name


@dataclass(frozen=True, eq=False)
class Series:
    """One signal of a stage: its samples and their times.

    Attributes:
        name: the signal's name (`fcctl.signals.SIGNALS`, docs/logs.md).
        time: (n,) time of each sample from the start of the stage [s].
        values: (n, ...) the samples; a pose is (x, y, z, qx, qy, qz, qw) per row.
        rate: "controller" (one sample per interface cycle) or "plant" (per plant step).
        unit: unit of the values ("m" for a pose: its position; the quaternion has none).
        frame: frame the values are expressed in ("" where none applies).
        doc: what the signal is.
        components: name of each component of a sample, flattened in C order
            (`components`): ("x", ..., "qw") for a pose.
        units: unit of each component.
    """

    name: str
    time: np.ndarray
    values: np.ndarray
    rate: str
    unit: str
    frame: str
    doc: str
    components: tuple[str, ...]
    units: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.values)

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        return np.asarray(self.values, dtype=dtype)

    def __repr__(self) -> str:
        where = f", frame {self.frame!r}" if self.frame else ""
        unit = f" [{self.unit}]" if self.unit else ""
        return (
            f"Series({self.name!r}{unit}{where}: {len(self)} samples at {self.rate} rate, "
            f"shape {self.values.shape})"
        )

    def columns(self) -> list[str]:
        """The table columns of this signal, one per component, with units."""
        return [
            column_name(self.name, c, u) for c, u in zip(self.components, self.units, strict=True)
        ]

    def to_pandas(self) -> pandas.DataFrame:
        """A DataFrame indexed by time [s], one column per component (`columns`).

        Raises:
            ModuleNotFoundError: pandas is not installed.
        """
        pd = require_pandas()
        flat = self.values.reshape(len(self.values), -1)
        index = pd.Index(self.time, name=TIME_COLUMN)
        return pd.DataFrame(
            {c: flat[:, k] for k, c in enumerate(self.columns())}, index=index, copy=False
        )


class Signals(Mapping[str, Series]):
    """The logged signals of one stage by name, each with its time.

    Holds what a stage log carries (docs/logs.md), so that a run in memory and the same run
    read back from its logs hold equal arrays: the signals the log has (not the true sensor
    deflection, which is not logged: the stage's `record` has it), those of the optional §2
    groups only when recorded, every `plant_decimation`-th plant sample, and the times on
    the log's grid of whole nanoseconds (`controller_time`, `plant_time`, [s]).

    Args:
        record: the stage's record.
        plant_decimation: keep every k-th plant-rate sample, starting with the first, as
            the log writer does (`logging.plant_decimation`); 1 for a record read from a log.
    """

    def __init__(self, record: StageRecord, plant_decimation: int = 1) -> None:
        self.record = record
        arrays = record.arrays()
        step = {CONTROLLER: 1, PLANT: max(1, plant_decimation)}
        self.controller_time: np.ndarray = _log_time(arrays[TIME[CONTROLLER]])
        self.plant_time: np.ndarray = _log_time(arrays[TIME[PLANT]][:: step[PLANT]])
        times = {CONTROLLER: self.controller_time, PLANT: self.plant_time}
        self._series: dict[str, Series] = {}
        for signal in SIGNALS:
            values = arrays[signal.name][:: step[signal.rate]]
            if not signal.logged or signal.name in TIME.values():
                continue
            if signal.group is not None and len(values) == 0:
                continue  # an optional group that was not recorded
            parts = components(signal, record.joint_names)
            self._series[signal.name] = Series(
                signal.name,
                times[signal.rate],
                values,
                signal.rate,
                signal.unit,
                signal.frame,
                signal.doc,
                tuple(c for c, _ in parts),
                tuple(u for _, u in parts),
            )

    def __getitem__(self, name: str) -> Series:
        try:
            return self._series[name]
        except KeyError:
            raise KeyError(
                f"no signal {name!r} in this stage; it has: {', '.join(self._series)}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._series)

    def __len__(self) -> int:
        return len(self._series)

    def __repr__(self) -> str:
        return f"Signals({', '.join(self._series)})"

    def to_pandas(self, rate: str = CONTROLLER) -> pandas.DataFrame:
        """Every signal of one rate as a DataFrame indexed by time [s], one column per
        component with its unit (`desired_pose.x [m]`).

        Args:
            rate: "controller" (one row per interface cycle) or "plant" (per plant step).

        Raises:
            ValueError: an unknown rate.
            ModuleNotFoundError: pandas is not installed.
        """
        if rate not in TIME:
            raise ValueError(f"rate must be {CONTROLLER!r} or {PLANT!r}, not {rate!r}")
        pd = require_pandas()
        frames = [s.to_pandas() for s in self._series.values() if s.rate == rate]
        if not frames:
            return pd.DataFrame(index=pd.Index(self.controller_time, name=TIME_COLUMN))
        return pd.concat(frames, axis=1)
