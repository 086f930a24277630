"""The boundary between the controller and the world: value types and the two ports.

The controller meets the world only here, once per interface cycle T0: it receives the
robot's measured state and the sensor's reading, and sends the robot a predictive trajectory
segment (the paper's §2). Whatever sits behind the ports — fcctl's simulated world (arm,
servo, sensor, tool, contact, object) or a real robot's driver — the controller cannot tell
the difference (as FZI's cartesian_controllers meet a simulator through the same read/write
as hardware).

Everything here is plain data: numpy arrays and Pinocchio poses, frames in the names as in
docs/design.md §2. This module imports nothing of fcctl, so that every layer can use it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, overload

import numpy as np
import pinocchio as pin

#: Controller phases (logged as `phase`): tare in free space, programmed free-space motion,
#: approach with contact detection armed, force control in contact.
PHASE_TARE, PHASE_FREE, PHASE_APPROACH, PHASE_CONTACT = 0, 1, 2, 3


@dataclass(frozen=True)
class RobotState:
    """What the robot reports in one interface cycle.

    Attributes:
        time: when the state was measured [s].
        joint_positions: measured joint positions [rad], in the model's joint order.
    """

    time: float
    joint_positions: np.ndarray


@dataclass(frozen=True)
class SensorReading:
    """One sample of the compliant sensor: its deflection ˢT_s' as a 6-vector.

    Attributes:
        time: when the sample was taken [s].
        deflection: (x, y, z [m], α, β, γ [rad]) of the moving side s' in the sensor frame s
            (rotation as a rotation vector), with the sensor's noise, bias and quantisation.
        saturated: (6,) bool, the axis is beyond the sensor's range: the value is not a
            measurement (reported, never silently clipped).
    """

    time: float
    deflection: np.ndarray
    saturated: np.ndarray


@dataclass(frozen=True)
class ObjectMeasurement:
    """A vision or distance measurement of the object (§2: moving objects).

    Attributes:
        time: when it was taken [s] (the controller knows its timestamp).
        displacement: object displacement since t = 0, world frame [m] (with noise).
    """

    time: float
    displacement: np.ndarray


@dataclass(frozen=True)
class Segment:
    """A predictive trajectory segment: tcp poses ʷT_d at absolute knot times (§2).

    Attributes:
        sent_at: controller time of the cycle that computed it [s].
        knot_times: (H,) absolute times of the knots [s]; knot i at sent_at + (i + 1)·T0.
        poses: H desired nominal tcp poses ʷT_d (a sequence; it may compute its knots only
            when the robot asks for them).
        wrench_world: desired wrench fd at the tcp, world-aligned [N, N m], for the robot's
            force feed-forward (§2.1).
    """

    sent_at: float
    knot_times: np.ndarray
    poses: Sequence[pin.SE3]
    wrench_world: np.ndarray


class LazyKnots(Sequence[pin.SE3]):
    """Knots defined by a function of their index, computed (once) when first read: the robot
    uses two of a segment's knots per cycle, unless packets are lost."""

    def __init__(self, count: int, knot: Callable[[int], pin.SE3]) -> None:
        self._knot = knot
        self._cache: list[pin.SE3 | None] = [None] * count

    def __len__(self) -> int:
        return len(self._cache)

    @overload
    def __getitem__(self, index: int) -> pin.SE3: ...
    @overload
    def __getitem__(self, index: slice) -> Sequence[pin.SE3]: ...
    def __getitem__(self, index: int | slice) -> pin.SE3 | Sequence[pin.SE3]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        pose = self._cache[index]
        if pose is None:
            pose = self._cache[index] = self._knot(index % len(self._cache))
        return pose


class RobotPort(Protocol):
    """The robot's side of the interface: its measured state in, a segment out, every T0."""

    def receive(self) -> RobotState:
        """The robot's newest measured state."""
        ...

    def send(self, segment: Segment) -> None:
        """Hand the robot the segment it follows from now on (it may arrive late or never)."""
        ...


class SensorPort(Protocol):
    """The compliant force-torque sensor, sampled once per interface cycle."""

    def read(self) -> SensorReading:
        """The newest deflection sample."""
        ...


class ObjectSensorPort(Protocol):
    """A vision or distance sensor that measures the object's displacement (§2), if any."""

    def read(self) -> ObjectMeasurement:
        """The newest measurement the controller has received."""
        ...
