"""`fcctl animate`: a 3D animation of one stage of a run, from its log and its config alone.

What is drawn (docs/animate.md): on the left the whole arm (links as thick lines through the
joint origins, from forward kinematics of the logged ``/joint_states``), the sensor, the tool
(a frame with five screwdrivers around the tcp) and the object's surface with the wheel hub;
on the right a close-up of the tool with a copy of it turned and shifted by K times the sensor
deflection (default K = 100), so that the tilt of the paper's Fig. 5/6, about a milliradian,
shows; in both the contact force as an arrow; in the corner the time, δ (§4.1), the force and
the tilt.

The deflection is the true one, ˢT_s' = (ʷT_s)⁻¹ ʷT_a' (ˢT_a)⁻¹ from the logged real tcp
``/fcctl/tcp_pose`` and the sensor frame of the logged joints (the sensor's reading adds noise
and quantisation to it). The exaggerated copy is ʷT_s · (K p, exp(K φ)) for the deflection
(p, φ = log R) — the parametrisation of the sensor's spring (docs/design.md §3).

Speed: the geometry of every frame is computed in bulk first; the figure is drawn once with
its fixed parts, and each frame restores that background and draws only the moving artists
into it (blitting), read back from the Agg buffer. matplotlib's PillowWriter would redraw
the whole figure through savefig for every frame, so the frames are written here: GIF with
Pillow (one palette, from frames spread over the stage and the drawing's colours), MP4 by
piping raw frames to ffmpeg (on PATH, or the binary of the optional ``imageio-ffmpeg``
package: ``pip install fcctl[video]``).
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from fcctl.config import load_experiment
from fcctl.errors import ConfigError
from fcctl.experiment.run_dir import CONFIG
from fcctl.files import replacing
from fcctl.model.arm import MountGeometry, load_arm
from fcctl.plots.run import read_run, require_complete
from fcctl.plots.style import new_figure
from fcctl.spatial import se3_from_config
from fcctl.status import COMPLETE

if TYPE_CHECKING:
    from fcctl.config import ExperimentConfig
    from fcctl.signals import StageRecord

#: Output formats by file suffix.
SUFFIXES = {".gif": "gif", ".mp4": "mp4"}
#: Defaults of `fcctl animate`: frames per second and the exaggeration of the deflection.
DEFAULT_FPS = 15
DEFAULT_EXAGGERATION = 100.0
#: Bounds: frames per second, and frames of one animation (a GIF is built in memory).
MAX_FPS = 120
MAX_FRAMES = 3600
#: Figure size [in] and resolution [dpi]: 800 x 400 pixels.
FIGURE_SIZE = (8.0, 4.0)
DPI = 100

#: Colours of the drawing (also put into the GIF's palette, so that none is lost).
COLORS = {
    "arm": "#f28c00",
    "wrist": "#6b6b6b",
    "joints": "#000000",
    "object": "#3a78c2",
    "tool": "#404040",
    "exaggerated": "#d62728",
    "force": "#2ca02c",
}

#: The screwdrivers' bolt circle [m] (a wheel hub's 5 x 112 mm) and their angles on it.
_BOLT_CIRCLE = 0.056
_SCREW_ANGLES = np.arange(5) * 2 * np.pi / 5

#: The force arrow's length per newton [m/N] in the overview and in the close-up (shorter
#: where the stage's largest force would not fit in the view).
_FORCE_SCALE = {"overview": 0.004, "closeup": 0.0015}


class AnimationError(ConfigError):
    """An animation that cannot be made as asked (bad input: exit code 2)."""


# -- geometry ---------------------------------------------------------------------------------


def pose_matrices(poses: np.ndarray) -> np.ndarray:
    """(n, 4, 4) homogeneous matrices of (n, 7) poses (x, y, z, qx, qy, qz, qw)."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 7)
    x, y, z, w = (poses[:, 3 + i] for i in range(4))
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    out = np.zeros((len(poses), 4, 4))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    out[:, :3, 3] = poses[:, :3]
    out[:, 3, 3] = 1.0
    return out


def deflection_vector(T_s_sp: pin.SE3) -> np.ndarray:
    """The deflection (p, φ) of ˢT_s': translation [m] and rotation vector log₃R [rad]."""
    return np.concatenate([T_s_sp.translation, pin.log3(T_s_sp.rotation)])


def exaggerated_deflection(T_s_sp: pin.SE3, factor: float) -> pin.SE3:
    """ˢT_s' with its deflection (p, φ) multiplied by `factor`: (K p, exp₃(K φ)).

    The tool copy of the animation sits at ʷT_s times this; `factor` 1 is the real tool.
    """
    p, phi = T_s_sp.translation, pin.log3(T_s_sp.rotation)
    return pin.SE3(pin.exp3(factor * phi), factor * p)


def tool_segments(tcp_offset: Sequence[float]) -> np.ndarray:
    """Line segments of the tool in the sensor's moving frame s' [m], shape (m, 2, 3).

    The tool of the paper's Fig. 1 and 8: a mounting plate under the sensor, a box frame
    hanging along x (the sensor's main axis, down), and five screwdrivers parallel to z (the
    pressing direction) on a bolt circle of 112 mm around the tcp d = ˢp_a, their tips in the
    tcp's plane.
    """
    dx, dy, dz = (float(v) for v in tcp_offset)
    front = dz - 0.12  # the screwdrivers are 12 cm long
    x0, x1 = 0.04, max(dx + 0.08, 0.2)
    y0, y1 = dy - 0.2, dy + 0.2
    z0, z1 = min(front - 0.14, -0.06), front
    corners = np.array(
        [[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)], dtype=float
    )
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    segments = [corners[[i, j]] for i, j in edges]
    middle = [(x0 + x1) / 2, dy, (z0 + z1) / 2]
    segments.append(np.array([[0.0, 0.0, 0.0], [x0, middle[1], middle[2]]]))  # mount
    for angle in _SCREW_ANGLES:
        tip = np.array([dx + _BOLT_CIRCLE * np.cos(angle), dy + _BOLT_CIRCLE * np.sin(angle), dz])
        segments.append(np.array([[tip[0], tip[1], front], tip]))
    return np.array(segments)


def object_outline(half_size: float, holes_at_screws: bool) -> tuple[np.ndarray, np.ndarray]:
    """The surface (a square of the car body, `half_size` [m] from its centre to a side) and
    the wheel hub (a circle with five threaded holes on the screwdrivers' bolt circle; turned
    between them unless `holes_at_screws`: the screws miss the holes in point-surface
    contact) in the object frame o, whose xy plane is the surface, as (k, 3) polylines with
    NaN breaks."""
    square = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float) * half_size
    ring = np.linspace(0, 2 * np.pi, 41)
    loops = [np.c_[0.12 * np.cos(ring), 0.12 * np.sin(ring)]]
    turn = 0.0 if holes_at_screws else np.pi / 5
    for angle in _SCREW_ANGLES + turn:
        centre = _BOLT_CIRCLE * np.array([np.cos(angle), np.sin(angle)])
        loops.append(centre + np.c_[0.008 * np.cos(ring), 0.008 * np.sin(ring)])
    hub = np.vstack([row for loop in loops for row in (loop, np.full((1, 2), np.nan))])
    return np.c_[square, np.zeros(len(square))], np.c_[hub, np.zeros(len(hub))]


@dataclass(frozen=True)
class StageGeometry:
    """What the animation draws, per frame, in world coordinates [m].

    Attributes:
        times: frame times [s].
        arm: (n, k, 3) points of the arm's polyline: the base, the joint origins, the
            flange, the sensor.
        tool: (n, m, 2, 3) segments of the real (deflected) tool.
        exaggerated: (n, m, 2, 3) segments of the tool copy with K times the deflection.
        deflection: (n, 6) true deflection (p [m], φ [rad]) of ˢT_s'.
        tcp: (n, 3) real tcp a'.
        force: (n, 3) contact force the tool exerts on the object, world axes [N].
        object_pose: (n, 4, 4) the object frame o.
        delta: (n,) δ of §4.1 at the last controller cycle before the frame.
        factor: K.
        moving_object: the object moves (its pose is logged), else it stays where it is.
        holes_at_screws: the screws are in the hub's holes (form fit), else between them.
    """

    times: np.ndarray
    arm: np.ndarray
    tool: np.ndarray
    exaggerated: np.ndarray
    deflection: np.ndarray
    tcp: np.ndarray
    force: np.ndarray
    object_pose: np.ndarray
    delta: np.ndarray
    factor: float
    moving_object: bool = False
    holes_at_screws: bool = False


def frame_times(record: StageRecord, fps: float) -> np.ndarray:
    """Frame instants every 1/fps from the first plant sample to the last [s]."""
    t = record.plant_time
    if len(t) == 0:
        return np.zeros(0)
    count = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    return t[0] + np.arange(count) / fps


def stage_geometry(
    record: StageRecord, config: ExperimentConfig, *, fps: float, factor: float
) -> StageGeometry:
    """Every frame's geometry of a stage (`StageGeometry`), from its record and its config.

    Raises:
        AnimationError: the log has no plant samples to draw.
    """
    times = frame_times(record, fps)
    if len(times) == 0:
        raise AnimationError.single(
            f"stage {record.stage}", "the log has no samples to animate (its run failed at once)"
        )
    plant = np.clip(np.searchsorted(record.plant_time, times, side="right") - 1, 0, None)
    control = np.searchsorted(record.controller_time, times, side="right") - 1
    mount = MountGeometry.from_config(config)
    T_w_b = se3_from_config(config.robot.base_pose)
    model, flange_id = load_arm(config.robot.urdf, config.robot.flange_frame, T_w_b)
    data = model.createData()
    segments = tool_segments(config.tool.tcp_offset)
    T_a_s = mount.T_s_a.inverse()
    arm, tool, exaggerated, deflection = [], [], [], []
    tcp_poses = pose_matrices(record.tcp_pose[plant])
    for k, i in enumerate(plant):
        pin.framesForwardKinematics(model, data, record.joint_position[i])
        T_w_f = data.oMf[flange_id]
        T_w_s = T_w_f * mount.T_f_s
        points = [T_w_b.translation, *(data.oMi[j].translation for j in range(1, model.njoints))]
        arm.append([*points, T_w_f.translation, T_w_s.translation])
        T_w_ap = pin.SE3(tcp_poses[k])
        T_s_sp = T_w_s.inverse() * T_w_ap * T_a_s
        deflection.append(deflection_vector(T_s_sp))
        tool.append(_transformed(T_w_s * T_s_sp, segments))
        exaggerated.append(_transformed(T_w_s * exaggerated_deflection(T_s_sp, factor), segments))
    wrench_rotation = tcp_poses[:, :3, :3]
    force = -np.einsum("nij,nj->ni", wrench_rotation, record.contact_wrench_tcp[plant, :3])
    if len(record.object_pose):
        object_pose = pose_matrices(record.object_pose[plant])
    else:
        T_w_o = se3_from_config(config.task.goal_pose) * se3_from_config(
            config.contact.object.offset
        )
        object_pose = np.broadcast_to(T_w_o.homogeneous, (len(times), 4, 4))
    delta = np.where(control >= 0, record.delta[np.clip(control, 0, None)], 0.0)
    return StageGeometry(
        times=times,
        arm=np.array(arm),
        tool=np.array(tool),
        exaggerated=np.array(exaggerated),
        deflection=np.array(deflection),
        tcp=tcp_poses[:, :3, 3],
        force=force,
        object_pose=np.asarray(object_pose),
        delta=delta,
        factor=float(factor),
        moving_object=bool(len(record.object_pose)),
        holes_at_screws=config.contact.type == "form_fit",
    )


def _transformed(T: pin.SE3, segments: np.ndarray) -> np.ndarray:
    return segments @ T.rotation.T + T.translation


def _polyline(segments: np.ndarray) -> np.ndarray:
    """(m, 2, 3) segments as one (3m, 3) polyline with NaN breaks (one artist)."""
    breaks = np.full((len(segments), 1, 3), np.nan)
    return np.concatenate([segments, breaks], axis=1).reshape(-1, 3)


def _arrow(start: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """An arrow from `start` along `vector` as a polyline: the shaft and two head strokes."""
    length = float(np.linalg.norm(vector))
    if length < 1e-9:
        return np.full((1, 3), np.nan)
    end = start + vector
    axis = vector / length
    side = np.cross(axis, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.cross(axis, [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    head = 0.25 * length
    nan = np.full(3, np.nan)
    return np.array(
        [start, end, nan, end, end - head * axis + 0.5 * head * side, nan, end,
         end - head * axis - 0.5 * head * side]
    )  # fmt: skip


# -- the stage of a run -----------------------------------------------------------------------


@dataclass(frozen=True)
class ChosenStage:
    """The stage to animate: its record, its status and what the run lacks."""

    stage: str
    status: str
    record: StageRecord
    incomplete: tuple[str, ...]


def choose_stage(run_dir: Path, stage: str | None, *, allow_incomplete: bool) -> ChosenStage:
    """The stage `stage` of the run (default: its last complete stage), read from its log.

    A run that is not complete is refused as `fcctl plot` refuses it, unless
    `allow_incomplete`; then a stage that did not complete can be animated too.

    Raises:
        ConfigError: not a run directory, an unreadable log or config.
        AnimationError: no such stage in the run.
        IncompleteRunError: the run is not complete (without `allow_incomplete`).
    """
    run = read_run(run_dir)
    if not allow_incomplete:
        require_complete(run, "animated", "animate")
    logged = {log.stage: log for log in run.stages}
    if stage is None:
        complete = [log for log in run.stages if log.status == COMPLETE]
        chosen = (complete or list(run.stages))[-1]
    elif stage in logged:
        chosen = logged[stage]
    else:
        raise AnimationError.single(
            str(run_dir),
            f"no stage {stage!r} in this run (its stage logs: {', '.join(logged)})",
            path="--stage",
        )
    return ChosenStage(chosen.stage, chosen.status, chosen.record, run.incomplete)


def run_config(run_dir: Path) -> ExperimentConfig:
    """The resolved config of a run (``config.yaml``), for the robot and tool geometry."""
    path = Path(run_dir) / CONFIG
    if not path.is_file():
        raise ConfigError.single(str(run_dir), f"not a run directory: no {CONFIG}")
    return load_experiment(path).config


# -- drawing ----------------------------------------------------------------------------------


class _Scene:
    """The figure and its artists; `frame(k)` renders frame k into the canvas by blitting.

    The fixed parts (axes, titles, the labels of the corner text, a standing object) are drawn
    once into the background; each frame restores it and draws the moving artists only.
    """

    def __init__(self, geometry: StageGeometry, title: str) -> None:
        from matplotlib.ticker import MaxNLocator

        self.g = g = geometry
        self.figure = figure = new_figure(FIGURE_SIZE, layout=None)
        figure.set_dpi(DPI)
        figure.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.93, wspace=0.0)
        self.axes = {
            "overview": figure.add_subplot(1, 2, 1, projection="3d"),
            "closeup": figure.add_subplot(1, 2, 2, projection="3d"),
        }
        self.lines: list[tuple[Any, Any, str]] = []  # (axes, line, key) of the moving ones
        self.outlines: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        half = self._limits()
        # The arrow's length per newton, shortened where the largest force would leave the view.
        largest = float(np.linalg.norm(g.force, axis=1).max(initial=0.0))
        self.force_scale = {
            name: min(_FORCE_SCALE[name], 0.7 * half[name] / max(largest, 1e-9)) for name in half
        }
        for name, ax in self.axes.items():
            ax.set_proj_type("ortho")
            ax.view_init(elev=18, azim=-60)
            ax.set_box_aspect((1, 1, 1))
            ax.tick_params(labelsize=6, pad=-2)
            for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
                axis.set_major_locator(MaxNLocator(4))
                axis.pane.set_alpha(0.15)
            surface = 0.4 if name == "overview" else 0.5 * half[name]
            self.outlines[name] = object_outline(surface, g.holes_at_screws)
            for key, width in (("surface", 1.2), ("hub", 1.0)):
                self._add(name, key, not g.moving_object, color=COLORS["object"], linewidth=width)
            if name == "overview":
                for key, color, width in (("arm_upper", "arm", 7), ("arm_wrist", "wrist", 5)):
                    self._add(
                        name, key, color=COLORS[color], linewidth=width, solid_capstyle="round"
                    )
                self._add(
                    name, "joints", color=COLORS["joints"], linestyle="none", marker="o",
                    markersize=3,
                )  # fmt: skip
            width = 1.0 if name == "overview" else 1.4
            self._add(name, "tool", color=COLORS["tool"], linewidth=width)
            if name == "closeup":
                self._add(name, "exaggerated", color=COLORS["exaggerated"], linewidth=1.4)
            self._add(name, "force", color=COLORS["force"], linewidth=2.0)
        self.axes["overview"].set_title("robot", fontsize=9, pad=0)
        self.axes["closeup"].set_title(
            f"tool (grey), deflection × {g.factor:g} (red), force (green)", fontsize=8, pad=0
        )
        figure.suptitle(title, fontsize=10, y=0.99)
        text: dict[str, Any] = {"fontsize": 9, "family": "monospace", "va": "top"}
        figure.text(0.01, 0.92, "t\nδ\nF\ntilt", **text)
        self.values = figure.text(0.06, 0.92, "", animated=True, **text)
        canvas = figure.canvas
        canvas.draw()
        self.background = canvas.copy_from_bbox(figure.bbox)  # type: ignore[attr-defined]

    def _add(self, axes: str, key: str, fixed: bool = False, **style: Any) -> None:
        """A line of `key`; a fixed one is drawn with the background, at frame 0's data."""
        ax = self.axes[axes]
        data = self._data(axes, key, 0)
        (line,) = ax.plot(data[:, 0], data[:, 1], data[:, 2], animated=not fixed, **style)
        if not fixed:
            self.lines.append((ax, line, key))

    def _limits(self) -> dict[str, float]:
        """Equal-aspect limits of both views; returns each view's half width [m]."""
        g = self.g
        origin = g.object_pose[:, :3, 3]
        points = np.vstack([g.arm.reshape(-1, 3), g.tool.reshape(-1, 3), origin])
        near = np.vstack([g.tool.reshape(-1, 3), g.exaggerated.reshape(-1, 3), g.tcp])
        return {
            "overview": self._cube(self.axes["overview"], points, 0.1),
            "closeup": self._cube(self.axes["closeup"], near, 0.08),
        }

    @staticmethod
    def _cube(ax: Any, points: np.ndarray, margin: float) -> float:
        low, high = np.nanmin(points, axis=0), np.nanmax(points, axis=0)
        centre, half = (low + high) / 2, float((high - low).max() / 2 + margin)
        for axis, c in zip("xyz", centre, strict=True):
            getattr(ax, f"set_{axis}lim")(c - half, c + half)
            getattr(ax, f"set_{axis}label")(f"{axis} [m]", fontsize=7, labelpad=-10)
        return half

    def _data(self, axes: str, key: str, k: int) -> np.ndarray:
        g = self.g
        if key == "arm_upper":
            return g.arm[k, :5]
        if key == "arm_wrist":
            return g.arm[k, 4:]
        if key == "joints":
            return g.arm[k]
        if key in ("surface", "hub"):
            T_w_o = g.object_pose[k]
            outline = self.outlines[axes][0 if key == "surface" else 1]
            return outline @ T_w_o[:3, :3].T + T_w_o[:3, 3]
        if key == "tool":
            return _polyline(g.tool[k])
        if key == "exaggerated":
            return _polyline(g.exaggerated[k])
        assert key == "force"
        return _arrow(g.tcp[k], g.force[k] * self.force_scale[axes])

    def frame(self, k: int) -> np.ndarray:
        """Frame k as an (h, w, 4) uint8 RGBA array (a view of the canvas: copy to keep)."""
        g = self.g
        canvas = self.figure.canvas
        canvas.restore_region(self.background)  # type: ignore[attr-defined]
        for ax, line, key in self.lines:
            data = self._data("overview" if ax is self.axes["overview"] else "closeup", key, k)
            line.set_data_3d(data[:, 0], data[:, 1], data[:, 2])
            ax.draw_artist(line)
        tilt = np.linalg.norm(g.deflection[k, 3:]) * 1e3
        self.values.set_text(
            f"= {g.times[k]:5.2f} s\n= {g.delta[k]:4.2f}\n"
            f"= {np.linalg.norm(g.force[k]):5.1f} N\n= {tilt:4.2f} mrad"
        )
        self.figure.draw_artist(self.values)
        return np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]


# -- writing ----------------------------------------------------------------------------------


def output_format(out: Path) -> str:
    """``gif`` or ``mp4`` from the file suffix of `out`.

    Raises:
        AnimationError: another suffix.
    """
    fmt = SUFFIXES.get(Path(out).suffix.lower())
    if fmt is None:
        raise AnimationError.single(
            str(out),
            f"unknown suffix {Path(out).suffix or '(none)'!r}: name a .gif or .mp4 file",
            path="--out",
        )
    return fmt


def ffmpeg() -> str | None:
    """An ffmpeg executable: on PATH, else the one of the optional imageio-ffmpeg package."""
    found = shutil.which("ffmpeg")
    if found:
        return found
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except RuntimeError:
        return None


def check_encoder(out: Path) -> None:
    """Refuse an unknown suffix, and an MP4 where no encoder is available (before any work).

    Raises:
        AnimationError: the problem, naming --out.
    """
    if output_format(out) == "mp4" and ffmpeg() is None:
        raise AnimationError.single(
            str(out),
            "MP4 needs ffmpeg, found neither on PATH nor from imageio-ffmpeg: install ffmpeg, "
            "or `pip install fcctl[video]`, or write a .gif",
            path="--out",
        )


def write_animation(geometry: StageGeometry, title: str, out: Path, fps: float) -> tuple[int, int]:
    """Render every frame and write them as a GIF or an MP4 (by `out`'s suffix), streamed
    frame by frame; `out` is replaced whole or left as it was. Returns (width, height).

    Raises:
        AnimationError: an unknown suffix, no MP4 encoder, or a failed write.
    """
    out = Path(out)
    fmt = output_format(out)
    check_encoder(out)
    scene = _Scene(geometry, title)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        with replacing(out) as tmp:
            write = _write_gif if fmt == "gif" else _write_mp4
            size = write(scene, len(geometry.times), tmp, fps)
    except OSError as exc:
        raise AnimationError.single(str(out), f"cannot write the animation: {exc}") from None
    return size


def _write_gif(scene: _Scene, count: int, path: Path, fps: float) -> tuple[int, int]:
    """Frames as a GIF with one palette, from frames spread over the stage and a swatch of
    every colour of the drawing (a thin line's colour is too rare to survive otherwise)."""
    from matplotlib.colors import to_rgb
    from PIL import Image

    def rgb(k: int) -> Image.Image:
        return Image.fromarray(scene.frame(k), "RGBA").convert("RGB")

    samples = [rgb(k) for k in np.linspace(0, count - 1, min(count, 6)).round().astype(int)]
    width, height = samples[0].size
    sheet = Image.new("RGB", (width, height * (len(samples) + 1)), "white")
    for i, sample in enumerate(samples):
        sheet.paste(sample, (0, i * height))
    swatch = width // len(COLORS)
    for i, color in enumerate(COLORS.values()):
        rgb_color = tuple(round(255 * c) for c in to_rgb(color))
        sheet.paste(
            rgb_color,
            (
                i * swatch,
                len(samples) * height,
                (i + 1) * swatch,
                len(samples) * height + height // 2,
            ),
        )
    palette = sheet.quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    first = rgb(0).quantize(palette=palette, dither=Image.Dither.NONE)
    rest = (rgb(k).quantize(palette=palette, dither=Image.Dither.NONE) for k in range(1, count))
    first.save(
        path, format="GIF", save_all=True, append_images=rest, duration=round(1000 / fps), loop=0
    )
    return first.size


def _write_mp4(scene: _Scene, count: int, path: Path, fps: float) -> tuple[int, int]:
    """Frames piped raw to ffmpeg (H.264, yuv420p: even sizes)."""
    executable = ffmpeg()
    assert executable is not None
    height, width = (n // 2 * 2 for n in scene.frame(0).shape[:2])
    command = [
        executable, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgba",
        "-s", f"{width}x{height}", "-framerate", f"{fps:g}", "-i", "-", "-an",
        "-vcodec", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", str(path),
    ]  # fmt: skip
    with subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE) as process:
        assert process.stdin is not None and process.stderr is not None
        try:
            for k in range(count):
                process.stdin.write(np.ascontiguousarray(scene.frame(k)[:height, :width]).data)
            process.stdin.close()
        except BrokenPipeError:
            pass  # ffmpeg ended: its message follows
        stderr = process.stderr.read()
        if process.wait():
            message = stderr.decode(errors="replace").strip().splitlines()
            raise OSError(f"ffmpeg failed: {message[-1] if message else process.returncode}")
    return width, height


# -- the command ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Animation:
    """What `animate_run` wrote: the file, the stage, the frame count, (width, height) in
    pixels, and the notes of an incomplete run (drawn with --allow-incomplete)."""

    path: Path
    stage: str
    frames: int
    size: tuple[int, int]
    incomplete: tuple[str, ...]


def animate_run(
    run_dir: Path,
    out: Path,
    *,
    stage: str | None = None,
    fps: float = DEFAULT_FPS,
    factor: float = DEFAULT_EXAGGERATION,
    allow_incomplete: bool = False,
) -> Animation:
    """Animate one stage of a run directory into `out` (.gif or .mp4); see the module.

    Raises:
        ConfigError: bad input (no such run or stage, a bad suffix, no MP4 encoder, a file
            that cannot be written), with the path or option named.
        IncompleteRunError: a run that is not complete, without `allow_incomplete`.
    """
    run_dir, out = Path(run_dir), Path(out)
    check_encoder(out)
    if not 0 < fps <= MAX_FPS:  # NaN too
        raise AnimationError.single("--fps", f"must be in (0, {MAX_FPS}], got {fps:g}")
    if not np.isfinite(factor):
        raise AnimationError.single("--exaggerate", f"must be a finite number, got {factor:g}")
    chosen = choose_stage(run_dir, stage, allow_incomplete=allow_incomplete)
    config = run_config(run_dir)
    geometry = stage_geometry(chosen.record, config, fps=fps, factor=factor)
    if len(geometry.times) > MAX_FRAMES:
        raise AnimationError.single(
            "--fps",
            f"{len(geometry.times)} frames for stage {chosen.stage} "
            f"({geometry.times[-1]:.1f} s) at {fps:g} per second; at most {MAX_FRAMES}: "
            "lower --fps",
        )
    status = "" if chosen.status == COMPLETE else f" ({chosen.status})"
    title = f"{config.name}: stage {chosen.stage}{status}"
    size = write_animation(geometry, title, out, fps)
    return Animation(out, chosen.stage, len(geometry.times), size, chosen.incomplete)
