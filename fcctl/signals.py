"""The signal schema: every array a stage records, declared once, and the `StageRecord`.

Each row of `SIGNALS` is one recorded array: its name (the `StageRecord` attribute), its rate
(one row per interface cycle T0, or per plant step), its per-sample shape (`JOINTS` stands for
the joint count), dtype, the optional feature group that records it, the log topic and message
field that carry it (docs/design.md §5), where a cycle's value comes from, and its unit and
frame. Recording (`StageRecord.allocate`, `CycleRecorder`), the log writer and reader
(`fcctl.logs`) derive everything they do per signal from this table.

Poses are (x, y, z, qx, qy, qz, qw) [m] in the world frame unless the row says otherwise;
wrenches are (fx, fy, fz, mx, my, mz) [N, N m]. Plant-rate rows hold the state at the beginning
of each plant step. The optional groups (`OPTIONAL_GROUPS`: interface, object, tracking,
impedance, feedforward) are recorded only when their feature is configured; otherwise their
arrays have no rows and the log has no topic for them.

This module is the foundation of recording and logging: it imports numpy and the status
values (`fcctl.status`) only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from fcctl.status import COMPLETE

#: The TF frames of the logs (docs/design.md §5): the world, the robot's base (the URDF's root
#: link), the sensor's fixed side and its moving flange (the deflection ˢT_s' between them),
#: the nominal tcp a (fixed to the sensor) and the real tcp a' (fixed to the moving flange),
#: the exaggerated copy of the moving flange and its tool, and the object's contact frame.
WORLD_FRAME, BASE_FRAME, SENSOR_FRAME, SENSOR_MOVING_FRAME, TCP_FRAME = (
    "world",
    "base",
    "sensor",
    "sensor_moving",
    "tcp",
)
TCP_REAL_FRAME, EXAGGERATED_FRAME, OBJECT_FRAME = "tcp_real", "sensor_moving_exaggerated", "object"

#: The compensation stages of paper §4, in the paper's order: a record's `stage`, a config's
#: ``controller.stage`` (`fcctl.config`), the log directories of a run. Here, at the bottom of
#: the layers, so that what only reads runs (`fcctl plot`) knows them without the config models.
STAGES = ("none", "4.2", "4.3", "4.4")

#: Rates of the signals: one sample per interface cycle T0, or per plant step.
CONTROLLER, PLANT = "controller", "plant"

#: Symbol in `Signal.shape` for the joint count of the record.
JOINTS = "joints"

#: The time signal of each rate; every logged signal of that rate is stamped with it.
TIME = {CONTROLLER: "controller_time", PLANT: "plant_time"}


@dataclass(frozen=True)
class Signal:
    """One recorded array.

    Attributes:
        name: attribute of `StageRecord`.
        rate: `CONTROLLER` or `PLANT`.
        shape: per-sample shape; `JOINTS` stands for the joint count.
        dtype: numpy dtype of the array.
        topic: log topic that carries it; None: not logged (the times are the log times
            and header stamps of every topic of their rate).
        field: dotted path of its field in the topic's message. A signal wider than the field's
            primitives spans them in message order: a Pose field holds (x, y, z, qx, qy, qz, qw).
        group: the optional feature group that records it; None: always recorded.
        source: where a cycle's value comes from for `CycleRecorder`: a dotted path into the
            named values of the cycle (``cycle.detection.delta``; a None on the way skips the
            signal in that cycle, its row keeping its zeros). None: written by others (the
            plant while it steps, the runner in bulk).
        convert: name of the conversion `CycleRecorder` applies to the source value
            (``pose``: a rigid transform to (x, y, z, qx, qy, qz, qw)).
        unit: unit of the values.
        frame: frame the values are expressed in ("" where none applies).
        doc: what the signal is.
        codes: for integer codes, the constants the values take.
    """

    name: str
    rate: str
    shape: tuple[int | str, ...]
    dtype: np.dtype[Any]
    topic: str | None
    field: str | None
    group: str | None = None
    source: str | None = None
    convert: str | None = None
    unit: str = ""
    frame: str = ""
    doc: str = ""
    codes: str | None = None

    def sample_shape(self, joint_count: int) -> tuple[int, ...]:
        """The per-sample shape with `JOINTS` replaced by `joint_count`."""
        return tuple(joint_count if n == JOINTS else int(n) for n in self.shape)

    @property
    def logged(self) -> bool:
        """True if a topic field carries the signal (the times are logged as stamps)."""
        return self.topic is not None or self.name in TIME.values()


_F8, _U1, _BOOL = np.dtype(np.float64), np.dtype(np.uint8), np.dtype(np.bool_)
_STATE = "/fcctl/controller/state"
_TRACKING = "/fcctl/object/tracking"
_IMPEDANCE = "/fcctl/impedance/state"
_DRIVE_ROBOT, _DRIVE_CONTROLLER = "/fcctl/drive/robot", "/fcctl/drive/controller"

#: The table: every recorded array, in the order of `StageRecord`.
SIGNALS: tuple[Signal, ...] = (
    # -- controller rate --------------------------------------------------------------------
    Signal("controller_time", CONTROLLER, (), _F8, None, None, source="cycle.time", unit="s",
           doc="interface instants"),
    Signal("reference_pose", CONTROLLER, (7,), _F8, "/fcctl/reference_pose", "pose",
           source="cycle.reference_pose", convert="pose", unit="m", frame="world",
           doc="programmed tcp pose x_r"),
    Signal("desired_pose", CONTROLLER, (7,), _F8, "/fcctl/desired_pose", "pose",
           source="cycle.desired_pose", convert="pose", unit="m", frame="world",
           doc="commanded tcp pose x_d after compensation"),
    Signal("actual_pose", CONTROLLER, (7,), _F8, "/fcctl/actual_pose", "pose",
           source="cycle.actual_pose", convert="pose", unit="m", frame="world",
           doc="x_a, forward kinematics of the nominal tcp from the measured joints"),
    Signal("measured_deflection", CONTROLLER, (7,), _F8, "/fcctl/sensor/deflection",
           "transform", unit="m", frame="sensor",
           doc="the controller's reading of ˢT_s' as a pose of sensor_moving in sensor "
           "(the runner converts the readings in bulk after the loop)"),
    Signal("saturated", CONTROLLER, (6,), _BOOL, _STATE, "saturated", source="saturated",
           frame="sensor", doc="reading beyond the sensor range, per axis x, y, z, α, β, γ"),
    Signal("measured_wrench_tcp", CONTROLLER, (6,), _F8, _STATE, "measured_wrench_tcp",
           source="cycle.measured_wrench_tcp", unit="N, N m", frame="tcp",
           doc="wrench exerted by the robot, from the tared reading"),
    Signal("desired_wrench_tcp", CONTROLLER, (6,), _F8, _STATE, "desired_wrench_tcp",
           source="cycle.desired_wrench_tcp", unit="N, N m", frame="tcp",
           doc="ftd, mtd after the ramp"),
    Signal("phase", CONTROLLER, (), _U1, _STATE, "phase", source="cycle.phase",
           doc="controller phase (fcctl.ports)", codes="PHASE_* constants"),
    Signal("contact_detected", CONTROLLER, (), _BOOL, _STATE, "contact_detected",
           source="contact_detected", doc="point-surface contact detected (§4.1)"),
    Signal("delta", CONTROLLER, (), _F8, _STATE, "delta", source="cycle.detection.delta",
           doc="factor δ of §4.1 in [0, 1]"),
    Signal("phi0", CONTROLLER, (3,), _F8, _STATE, "phi0", source="cycle.detection.phi0",
           unit="rad", frame="tcp", doc="expected rotational displacement at the tcp φ0"),
    Signal("measured_rotation_tcp", CONTROLLER, (3,), _F8, _STATE, "measured_rotation_tcp",
           source="cycle.measured_rotation_tcp", unit="rad", frame="tcp",
           doc="measured rotational displacement ᵃφ_a'"),
    Signal("condition_torque", CONTROLLER, (), _F8, _STATE, "condition_torque",
           source="cycle.detection.condition_torque",
           doc="§4.1 condition 1 in [0, 1]: no torque at the tcp (against the noise) and "
           "ᵃφ_a' near φ0"),
    Signal("condition_orientation", CONTROLLER, (), _F8, _STATE, "condition_orientation",
           source="cycle.detection.condition_orientation",
           doc="§4.1 condition 2 in [0, 1]: the surface orientation estimate is uncertain or "
           "far from the tcp orientation"),
    Signal("object_rotation", CONTROLLER, (3,), _F8, _STATE, "object_rotation",
           source="cycle.detection.object_rotation", unit="rad", frame="reference",
           doc="Kalman estimate of the object (surface) orientation relative to the "
           "reference pose"),
    Signal("object_rotation_std", CONTROLLER, (), _F8, _STATE, "object_rotation_std",
           source="cycle.detection.object_rotation_std", unit="rad",
           doc="its standard deviation (root of the largest variance)"),
    # -- plant rate: written by the plant while it steps (fcctl.plant.multibody) ------------
    Signal("plant_time", PLANT, (), _F8, None, None, unit="s", doc="plant steps"),
    Signal("tcp_pose", PLANT, (7,), _F8, "/fcctl/tcp_pose", "pose", unit="m", frame="world",
           doc="real tcp a' (ground truth)"),
    Signal("contact_wrench_tcp", PLANT, (6,), _F8, "/fcctl/contact/wrench", "wrench",
           unit="N, N m", frame="tcp", doc="true contact wrench on the tool at the tcp"),
    Signal("deflection", PLANT, (6,), _F8, None, None, unit="m, rad", frame="sensor",
           doc="true sensor deflection (x, y, z, α, β, γ); not a topic of its own: /tf's "
           "sensor → sensor_moving shows it (fcctl.experiment.scene)"),
    Signal("joint_position", PLANT, (JOINTS,), _F8, "/joint_states", "position", unit="rad"),
    Signal("joint_velocity", PLANT, (JOINTS,), _F8, "/joint_states", "velocity",
           unit="rad/s"),
    Signal("joint_effort", PLANT, (JOINTS,), _F8, "/joint_states", "effort", unit="N m"),
    # -- optional groups --------------------------------------------------------------------
    Signal("packet_status", CONTROLLER, (), _U1, "/fcctl/interface/state", "packet",
           group="interface", source="packet_status", codes="PACKET_*",
           doc="fate of the segment sent in the cycle (0 on time, 1 lost, 2 late)"),
    Signal("segment_age", CONTROLLER, (), _F8, "/fcctl/interface/state", "segment_age",
           group="interface", source="robot.segment_age", unit="s",
           doc="now minus the time the segment the robot executes was computed (−1: none)"),
    Signal("starved", CONTROLLER, (), _BOOL, "/fcctl/interface/state", "starved",
           group="interface", source="robot.starved",
           doc="the robot ran past the end of its segment and holds its last knot"),
    Signal("object_pose", PLANT, (7,), _F8, "/fcctl/object/pose", "pose", group="object",
           unit="m", frame="world", doc="the object's contact frame (ground truth)"),
    Signal("object_measured", CONTROLLER, (3,), _F8, _TRACKING, "measured_displacement",
           group="tracking", source="measurement.displacement", unit="m", frame="world",
           doc="the newest object measurement the controller has, displacement since t = 0"),
    Signal("object_measurement_age", CONTROLLER, (), _F8, _TRACKING, "measurement_age",
           group="tracking", source="measurement_age", unit="s", doc="its age"),
    Signal("object_estimate", CONTROLLER, (3,), _F8, _TRACKING, "estimated_displacement",
           group="tracking", source="estimated_displacement", unit="m", frame="world",
           doc="the controller's estimate of the displacement now"),
    Signal("object_velocity_estimate", CONTROLLER, (3,), _F8, _TRACKING, "estimated_velocity",
           group="tracking", source="tracking.velocity", unit="m/s", frame="world",
           doc="the controller's estimate of the object velocity"),
    Signal("explicit_modification", CONTROLLER, (6,), _F8, _IMPEDANCE,
           "explicit_modification", group="impedance", source="cycle.explicit_modification",
           unit="m, rad", frame="reference", doc="ʳx_e of §2.2 (x, y, z, α, β, γ)"),
    Signal("impedance_modification", CONTROLLER, (6,), _F8, _IMPEDANCE, "modification",
           group="impedance", source="cycle.modification", unit="m, rad", frame="reference",
           doc="ʳx_d of §2.2, commanded (x, y, z, α, β, γ)"),
    Signal("nominal_wrench_tcp", CONTROLLER, (6,), _F8, _IMPEDANCE, "nominal_wrench_tcp",
           group="impedance", source="cycle.nominal_wrench_tcp", unit="N, N m", frame="tcp",
           doc="the desired wrench before the adaptation (desired_wrench_tcp is after it)"),
    Signal("feedforward_wrench", CONTROLLER, (6,), _F8, "/fcctl/robot/feedforward_wrench",
           "wrench", group="feedforward", source="robot.active.wrench_world",
           unit="N, N m", frame="world-aligned at the tcp",
           doc="fd of the segment the robot executes (§2.1)"),
    Signal("feedforward_torque", CONTROLLER, (JOINTS,), _F8,
           "/fcctl/robot/feedforward_torque", "effort", group="feedforward",
           source="robot.tau_contact", unit="N m", doc="τcd = Jᵀ fd per joint (§2.1)"),
    # -- fcctl drive: the robot's packets (at the plant rate: a drive's plant is the robot,
    # one row per packet) and the controller's cycles on the drive's clock -------------------
    Signal("answer_latency", PLANT, (), _F8, _DRIVE_ROBOT, "answer_latency", group="drive",
           unit="s", doc="a robot packet's arrival to its answer's send"),
    Signal("execution_time", PLANT, (), _F8, _DRIVE_ROBOT, "execution_time", group="drive",
           unit="s", doc="when the robot executes the answer: its target's sample time"),
    Signal("command_state", PLANT, (), _U1, _DRIVE_ROBOT, "command_state", group="drive",
           codes="COMMAND_*", doc="the supervisor's state (following, stopping, stopped)"),
    Signal("commanded_position", PLANT, (JOINTS,), _F8, _DRIVE_ROBOT, "commanded_position",
           group="drive", unit="rad", doc="the joints the answer commands"),
    Signal("cycle_duration", CONTROLLER, (), _F8, _DRIVE_CONTROLLER, "duration",
           group="drive", source="timing.duration", unit="s",
           doc="the controller cycle's computation on the drive's clock"),
    Signal("cycle_lateness", CONTROLLER, (), _F8, _DRIVE_CONTROLLER, "lateness",
           group="drive", source="timing.lateness", unit="s",
           doc="how late the controller cycle began after its due time"),
)  # fmt: skip

#: The rows by name.
BY_NAME: dict[str, Signal] = {s.name: s for s in SIGNALS}

#: Names of the plant-rate arrays; every other array is controller rate.
PLANT_RATE = frozenset(s.name for s in SIGNALS if s.rate == PLANT)

#: The optional arrays by the feature that records them (`StageRecord.allocate(groups=...)`).
OPTIONAL_GROUPS: dict[str, tuple[str, ...]] = {}
for _signal in SIGNALS:
    if _signal.group is not None:
        OPTIONAL_GROUPS.setdefault(_signal.group, ())
        OPTIONAL_GROUPS[_signal.group] += (_signal.name,)
del _signal

_METADATA = ("stage", "joint_names", "status", "message")


class StageRecord:
    """The arrays of one simulated stage, one attribute per row of `SIGNALS`.

    Controller-rate arrays have ``n_c`` rows, plant-rate arrays ``n_p`` rows; an optional
    group that was not recorded has arrays without rows. See `SIGNALS` for each array's
    shape, unit and frame.

    Args:
        stage: compensation stage (none, 4.2, 4.3, 4.4).
        joint_names: the robot's joints, in the order of the joint arrays.
        status: `COMPLETE`, `FAILED` or `INTERRUPTED` (fcctl.status).
        message: why the run stopped early ("" when complete).
        **arrays: arrays by signal name; the others are empty (no rows).

    Raises:
        TypeError: a keyword that names no signal.
    """

    stage: str
    joint_names: tuple[str, ...]
    status: str
    message: str

    def __init__(
        self,
        stage: str,
        joint_names: tuple[str, ...],
        status: str = COMPLETE,
        message: str = "",
        **arrays: np.ndarray,
    ) -> None:
        if unknown := sorted(arrays.keys() - BY_NAME.keys()):
            raise TypeError(f"StageRecord has no signal {', '.join(unknown)}")
        values = self.__dict__
        values.update(stage=stage, joint_names=joint_names, status=status, message=message)
        joint_count = len(joint_names)
        for signal in SIGNALS:
            array = arrays.get(signal.name)
            if array is None:
                array = np.zeros((0, *signal.sample_shape(joint_count)), dtype=signal.dtype)
            values[signal.name] = array

    def __getattr__(self, name: str) -> np.ndarray:
        # Tells type checkers that every signal is an ndarray attribute; at run time only
        # reached for names that are not set, as __init__ sets every signal.
        raise AttributeError(f"StageRecord has no signal {name!r}")

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in BY_NAME and name not in _METADATA:
            raise AttributeError(f"StageRecord has no signal {name!r}")
        self.__dict__[name] = value

    def __repr__(self) -> str:
        rows = {rate: len(self.__dict__[name]) for rate, name in TIME.items()}
        groups = [g for g in OPTIONAL_GROUPS if self.has(g)]
        return (
            f"StageRecord(stage={self.stage!r}, status={self.status!r}, "
            f"n_c={rows[CONTROLLER]}, n_p={rows[PLANT]}, groups={groups})"
        )

    @classmethod
    def allocate(
        cls,
        stage: str,
        joint_names: tuple[str, ...],
        n_c: int,
        n_p: int,
        groups: Iterable[str] = frozenset(),
    ) -> StageRecord:
        """Zeroed buffers, filled in place by the run loop: every signal with its rows, but
        those of the optional groups not in `groups` (names of `OPTIONAL_GROUPS`).

        Raises:
            ValueError: an unknown group.
        """
        groups = frozenset(groups)
        if unknown := sorted(groups - OPTIONAL_GROUPS.keys()):
            raise ValueError(f"unknown record groups {unknown}")
        rows = {CONTROLLER: n_c, PLANT: n_p}
        joint_count = len(joint_names)
        arrays = {
            s.name: np.zeros((rows[s.rate], *s.sample_shape(joint_count)), dtype=s.dtype)
            for s in SIGNALS
            if s.group is None or s.group in groups
        }
        return cls(stage, joint_names, COMPLETE, "", **arrays)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every signal's array by name, in the order of `SIGNALS`."""
        return {s.name: self.__dict__[s.name] for s in SIGNALS}

    def has(self, group: str) -> bool:
        """True if the optional group was recorded (its arrays have rows)."""
        return len(self.__dict__[OPTIONAL_GROUPS[group][0]]) > 0

    def truncated(self, n_c: int, n_p: int) -> StageRecord:
        """The first n_c controller and n_p plant samples (a run that stopped early)."""
        return self.rows(slice(0, n_c), slice(0, n_p))

    def rows(self, cycles: slice, steps: slice) -> StageRecord:
        """Rows `cycles` of the controller-rate and `steps` of the plant-rate arrays (views;
        an optional group not recorded stays without rows)."""
        rows = {CONTROLLER: cycles, PLANT: steps}
        arrays = {s.name: self.__dict__[s.name][rows[s.rate]] for s in SIGNALS}
        return StageRecord(self.stage, self.joint_names, self.status, self.message, **arrays)

    def cycle_recorder(
        self, conversions: Mapping[str, Callable[[Any], Any]] | None = None
    ) -> CycleRecorder:
        """A `CycleRecorder` into this record's controller-rate arrays."""
        return CycleRecorder(self, conversions)


class CycleRecorder:
    """Records one interface cycle into a record's controller-rate arrays, from named values.

    Every controller-rate signal with a `Signal.source` whose array has rows (its group was
    recorded) is written from that source: ``cycle.detection.delta`` is
    ``values["cycle"].detection.delta``. A None on the way (no detection in this cycle, no
    impedance output) skips the signal for the cycle, its row keeping its zeros.

    The run loop calls `put` 1200 times a stage, and a generic walk over the table costs
    several times the assignments themselves; so the plan is turned once into the straight
    code one would write by hand (one attribute walk per source object, one row assignment
    per signal), as `dataclasses` does for ``__init__``. `source` holds that code.

    Args:
        record: the record to fill (`StageRecord.allocate`).
        conversions: the functions the table's `Signal.convert` names, e.g.
            ``{"pose": pose7}``.

    Raises:
        ValueError: a conversion the recorded signals need is not given, or a source that is
            not a dotted path of identifiers.
    """

    def __init__(
        self, record: StageRecord, conversions: Mapping[str, Callable[[Any], Any]] | None = None
    ) -> None:
        conversions = dict(conversions or {})
        parents: dict[tuple[str, tuple[str, ...]], list[tuple[Signal, str | None]]] = {}
        for signal in SIGNALS:
            array = record.__dict__[signal.name]
            if signal.rate != CONTROLLER or signal.source is None or len(array) == 0:
                continue
            if signal.convert is not None and signal.convert not in conversions:
                raise ValueError(f"{signal.name}: no conversion {signal.convert!r} given")
            root, *path = signal.source.split(".")
            if not all(name.isidentifier() for name in path):
                raise ValueError(f"{signal.name}: bad source {signal.source!r}")
            leaf = path.pop() if path else None
            parents.setdefault((root, tuple(path)), []).append((signal, leaf))
        #: The keys `put` reads from its values.
        self.keys = frozenset(root for root, _ in parents)
        scope: dict[str, Any] = {f"convert_{k}": f for k, f in conversions.items()}
        lines = ["def put(index, values):"]
        for (root, walk), leaves in parents.items():
            lines.append(f"    value = values[{root!r}]")
            indent = "    "
            for name in walk:
                lines += [f"{indent}if value is not None:", f"{indent}    value = value.{name}"]
                indent += "    "
            lines.append(f"{indent}if value is not None:")
            indent += "    "
            for signal, leaf in leaves:
                scope[f"array_{signal.name}"] = record.__dict__[signal.name]
                item = "value" if leaf is None else "item"
                if signal.convert is not None:
                    item = f"convert_{signal.convert}({item})"
                assign = f"array_{signal.name}[index] = {item}"
                if leaf is None:  # the value itself, checked above
                    lines.append(f"{indent}{assign}")
                else:
                    lines += [
                        f"{indent}item = value.{leaf}",
                        f"{indent}if item is not None:",
                        f"{indent}    {assign}",
                    ]
        lines.append("    return None")
        #: The generated code of `put`.
        self.source = "\n".join(lines)
        exec(compile(self.source, f"<CycleRecorder of {record.stage}>", "exec"), scope)
        self._put: Callable[[int, Mapping[str, Any]], None] = scope["put"]

    def put(self, index: int, values: Mapping[str, Any]) -> None:
        """Write row `index` of every planned signal from `values` (by source root name)."""
        self._put(index, values)
