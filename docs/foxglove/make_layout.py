"""Write docs/foxglove/fcctl.json, the Foxglove layout for fcctl runs (docs/foxglove/README.md).

The layout is in the format Foxglove's "Export..." writes and "Import from file..." reads
(``configById``, ``globalVariables``, ``userNodes``, ``playbackConfig`` and the ``layout``
tree of panel ids). Each panel's configuration is built with the typed layout classes of the
Foxglove SDK (``foxglove.layouts``, from the ``foxglove-sdk`` package), so that its field names
and values are those the SDK declares for the panel, not typed by hand. The two user scripts
(scripts/*.ts) compute what the paper's figures plot and the logs do not carry directly.

Run: ``python docs/foxglove/make_layout.py`` (tests/logs/test_foxglove_layout.py checks that
the shipped file is what this writes).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import foxglove.layouts as fl

HERE = Path(__file__).resolve().parent
LAYOUT = HERE / "fcctl.json"
SCRIPTS = {
    "fcctl-desired-deviation": ("x_d and beta_d (Fig. 9-12)", "desired_deviation.ts"),
    "fcctl-contact-force": ("contact force (Fig. 9-12)", "contact_force.ts"),
}
STATE = "/fcctl/controller/state"
DEVIATION = "/studio_script/fcctl/desired_deviation"
FORCE = "/studio_script/fcctl/contact_force"

#: Frames whose axes the 3D panels show; the others' axes are hidden (the robot is drawn).
SHOWN_FRAMES = ("world", "tcp", "tcp_real", "sensor_moving_exaggerated", "object")
HIDDEN_FRAMES = (
    "base",
    "link_1",
    "link_2",
    "link_3",
    "link_4",
    "link_5",
    "link_6",
    "flange",
    "sensor",
    "sensor_moving",
)


def _config(settings: Any, title: str) -> dict[str, Any]:
    """A panel configuration as the SDK serializes it, with the panel's title."""
    return {**json.loads(settings.to_json()), "foxglovePanelTitle": title}


def three_d(title: str, follow: str, mode: str, camera: fl.ThreeDeeCameraState) -> dict[str, Any]:
    """A 3D panel: the cell's URDF from /robot_description, posed by /tf and /tf_static."""
    transforms = {
        f"frame:{f}": fl.BaseRendererLayerSettingsTransform(visible=True) for f in SHOWN_FRAMES
    }
    transforms |= {
        f"frame:{f}": fl.BaseRendererLayerSettingsTransform(visible=False) for f in HIDDEN_FRAMES
    }
    config = fl.ThreeDeeConfig(
        follow_tf=follow,
        follow_mode=mode,  # type: ignore[arg-type]
        camera_state=camera,
        scene=fl.BaseRendererSceneSettings(
            transforms=fl.BaseRendererTransforms(show_label=True, label_size=0.02, axis_size=0.08)
        ),
        transforms=transforms,  # type: ignore[arg-type]
        topics={
            "/robot_description": fl.BaseRendererUrdfTopicSettings(
                visible=True, control_mode="transforms", display_mode="visual"
            ),
            "/fcctl/object/pose": fl.BaseRendererPoseTopicSettings(visible=False),
        },
        layers={
            "grid": fl.BaseRendererGridLayerSettings(
                layer_id="foxglove.Grid", label="Grid", visible=True, frame_id="world",
                size=4.0, divisions=40, line_width=1.0, color="#24242480",
                position=(1.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0), order=1,
            )
        },
    )  # fmt: skip
    return _config(config, title)


def plot(title: str, series: list[fl.PlotSeries], y_label: str) -> dict[str, Any]:
    """A time plot on the log time (simulation time), synced with the other plots."""
    config = fl.PlotConfig(
        paths=series,
        show_legend=True,
        legend_display="top",
        show_x_axis_labels=True,
        show_y_axis_labels=True,
        is_synced=True,
        x_axis_val="timestamp",
        y_axis_label=y_label,
    )
    return _config(config, title)


def series(path: str, label: str, color: str, *, dashed: bool = False) -> fl.PlotSeries:
    return fl.PlotSeries(
        value=path,
        label=label,
        color=color,
        enabled=True,
        timestamp_method="receiveTime",
        line_style="dashed" if dashed else "solid",
    )


def state_transitions() -> dict[str, Any]:
    """The controller's phase (0 tare, 1 free, 2 approach, 3 contact) and contact flag."""
    rows = (
        ("phase", "phase (0 tare, 1 free, 2 approach, 3 contact)"),
        ("contact_detected", "contact detected (§4.1)"),
    )
    config = fl.StateTransitionsConfig(
        paths=[
            fl.StateTransitionsSeries(
                value=f"{STATE}.{field}", label=label, timestamp_method="receiveTime"
            )
            for field, label in rows
        ],
        is_synced=True,
        show_legend=True,
    )
    return _config(config, "controller state")


def _split(direction: str, items: list[tuple[str | dict[str, Any], float]]) -> str | dict:
    """A mosaic tree of `items` (panel id or subtree, weight) side by side in `direction`."""
    (first, weight), *rest = items
    if not rest:
        return first
    total = weight + sum(w for _, w in rest)
    return {
        "direction": direction,
        "first": first,
        "second": _split(direction, rest),
        "splitPercentage": round(100.0 * weight / total, 3),
    }


def layout() -> dict[str, Any]:
    """The whole layout: the 3D views left, the figures' plots and the controller state right."""
    panels = {
        "3D!fcctl-cell": three_d(
            "cell: robot, sensor, tool (translucent copy: deflection x 100), hub",
            "world",
            "follow-none",
            fl.ThreeDeeCameraState(distance=5.0, perspective=True, phi=65.0, theta_offset=-60.0,
                                   target=(1.2, 0.0, 0.8), target_offset=(0.0, 0.0, 0.0),
                                   target_orientation=(0.0, 0.0, 0.0, 1.0), fovy=45.0, near=0.01,
                                   far=1000.0),
        ),
        "3D!fcctl-tool": three_d(
            "tool close-up: nominal tcp (blue), real tcp (red), exaggerated copy (cyan)",
            "tcp",
            "follow-position",
            fl.ThreeDeeCameraState(distance=1.6, perspective=True, phi=80.0, theta_offset=90.0,
                                   target=(0.0, 0.0, 0.0), target_offset=(0.0, 0.0, 0.0),
                                   target_orientation=(0.0, 0.0, 0.0, 1.0), fovy=45.0, near=0.01,
                                   far=1000.0),
        ),
        "Plot!fcctl-x": plot(
            "x_d: desired position relative to the reference (Fig. 9 / 11)",
            [series(f"{DEVIATION}.x_mm", "x_d [mm]", "#1f77b4")],
            "x [mm]",
        ),
        "Plot!fcctl-beta": plot(
            "beta_d: desired tilt relative to the reference (Fig. 10 / 12)",
            [series(f"{DEVIATION}.beta_mrad", "beta_d [mrad]", "#1f77b4")],
            "beta [mrad]",
        ),
        "Plot!fcctl-force": plot(
            "contact force along tcp z (Fig. 9/10, 11/12 lower panel)",
            [
                series(f"{FORCE}.force_n", "contact force -f_z (ground truth)", "#d62728"),
                series(f"{STATE}.measured_wrench_tcp.force.z", "measured f_z", "#ff7f0e"),
                series(f"{STATE}.desired_wrench_tcp.force.z", "desired f_d", "#000", dashed=True),
            ],
            "force [N]",
        ),
        "Plot!fcctl-delta": plot(
            "delta of §4.1 (Fig. 9/10, 11/12 upper panel)",
            [
                series(f"{STATE}.delta", "delta", "#2ca02c"),
                series(f"{STATE}.condition_torque", "condition 1", "#9467bd", dashed=True),
                series(f"{STATE}.condition_orientation", "condition 2", "#8c564b", dashed=True),
            ],
            "delta",
        ),
        "StateTransitions!fcctl-state": state_transitions(),
    }  # fmt: skip
    views = _split("column", [("3D!fcctl-cell", 3.0), ("3D!fcctl-tool", 2.0)])
    figures = _split(
        "column",
        [
            ("Plot!fcctl-x", 1.0),
            ("Plot!fcctl-beta", 1.0),
            ("Plot!fcctl-force", 1.0),
            ("Plot!fcctl-delta", 1.0),
            ("StateTransitions!fcctl-state", 0.6),
        ],
    )
    user_nodes = {
        node_id: {"name": name, "sourceCode": (HERE / "scripts" / file).read_text(encoding="utf-8")}
        for node_id, (name, file) in SCRIPTS.items()
    }
    return {
        "configById": panels,
        "globalVariables": {},
        "userNodes": user_nodes,
        "playbackConfig": {"speed": 1.0},
        "layout": _split("row", [(views, 1.1), (figures, 1.0)]),
    }


def text() -> str:
    """The layout file's text."""
    return json.dumps(layout(), indent=2, ensure_ascii=False) + "\n"


if __name__ == "__main__":
    LAYOUT.write_text(text(), encoding="utf-8")
    print(f"wrote {LAYOUT}")
