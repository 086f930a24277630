"""The 3D scene of a stage bag: /robot_description, /tf_static and /tf (docs/design.md §5).

What a Foxglove or RViz user needs to see the robot: the URDF as a std_msgs/String on
``/robot_description`` and the fixed transforms as one tf2_msgs/TFMessage on ``/tf_static``,
both once, at the stage's first log time, offered with transient-local durability (as
robot_state_publisher offers them, so that a late subscriber of a replay still gets them); the
moving transforms on ``/tf``, one TFMessage per sample with the same frames in every message.
The scene's arrays are computed by the caller (`fcctl.experiment.scene`, which knows the
kinematics); this module only checks and encodes them, /tf in bulk with one `CdrLayout`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcctl.logs.cdr import CdrLayout, EncodedMessages
from fcctl.logs.errors import LogError
from fcctl.logs.topics import split_stamps, stamp_columns

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

ROBOT_DESCRIPTION, TF_STATIC, TF = "/robot_description", "/tf_static", "/tf"
STRING, TF_MESSAGE = "std_msgs/msg/String", "tf2_msgs/msg/TFMessage"

#: The topics of the scene, in the order of the bag's connections (after the signal topics).
SCENE_TOPICS = ((TF, TF_MESSAGE), (TF_STATIC, TF_MESSAGE), (ROBOT_DESCRIPTION, STRING))

#: Leaves of a geometry_msgs/Transform in pose order (x, y, z, qx, qy, qz, qw).
_POSE_LEAVES = tuple(
    f"transforms.transform.{part}.{axis}"
    for part, axes in (("translation", "xyz"), ("rotation", "xyzw"))
    for axis in axes
)


@dataclass(frozen=True)
class Scene:
    """What the 3D view of a stage needs, computed by the caller.

    Attributes:
        description: the URDF text for /robot_description (its link names are the frames).
        static_frames: (parent, child) of each fixed transform, for /tf_static.
        static_poses: (len(static_frames), 7) pose of each child in its parent
            (x, y, z, qx, qy, qz, qw) [m].
        frames: (parent, child) of each moving transform, the same in every /tf message.
        times: (n,) the /tf samples' times [s] (log time and header stamps).
        poses: (n, len(frames), 7) each moving child's pose in its parent per sample.
    """

    description: str
    static_frames: tuple[tuple[str, str], ...]
    static_poses: np.ndarray
    frames: tuple[tuple[str, str], ...]
    times: np.ndarray
    poses: np.ndarray

    def check(self) -> None:
        """Raise LogError if the arrays do not fit the frames, or a frame has two parents."""
        n = len(self.times)
        if np.shape(self.static_poses) != (len(self.static_frames), 7):
            raise LogError(
                f"scene: static_poses has shape {np.shape(self.static_poses)}, "
                f"expected ({len(self.static_frames)}, 7)"
            )
        if np.shape(self.poses) != (n, len(self.frames), 7):
            raise LogError(
                f"scene: poses has shape {np.shape(self.poses)}, "
                f"expected ({n}, {len(self.frames)}, 7)"
            )
        children = [child for _, child in (*self.static_frames, *self.frames)]
        if twice := sorted({c for c in children if children.count(c) > 1}):
            raise LogError(f"scene: frames with more than one parent: {', '.join(twice)}")
        if not (np.all(np.isfinite(self.static_poses)) and np.all(np.isfinite(self.poses))):
            raise LogError("scene: transforms that are not finite")


def encode_scene(
    scene: Scene, stamps_ns: np.ndarray, start_ns: int, store: Typestore
) -> list[tuple[str, str, np.ndarray, EncodedMessages]]:
    """(topic, msgtype, log times [ns], messages) of `SCENE_TOPICS`, in that order.

    Args:
        scene: the checked scene.
        stamps_ns: the /tf samples' times as int64 ns (the writer's conversion of
            `Scene.times`).
        start_ns: log time of the once-only messages (/tf_static, /robot_description).
    """
    once = np.array([start_ns], dtype=np.int64)
    moving = _transforms(store, scene.frames, stamps_ns, scene.poses)
    fixed = _transforms(store, scene.static_frames, once, scene.static_poses[None])
    text = CdrLayout(store, STRING, constants={"data": scene.description}).encode({}, 1)
    return [
        (TF, TF_MESSAGE, stamps_ns, moving),
        (TF_STATIC, TF_MESSAGE, once, fixed),
        (ROBOT_DESCRIPTION, STRING, once, text),
    ]


def _transforms(
    store: Typestore,
    frames: Sequence[tuple[str, str]],
    stamps_ns: np.ndarray,
    poses: np.ndarray,
) -> EncodedMessages:
    """TFMessages of the same frames, one per row of `poses` (n, len(frames), 7), in bulk."""
    layout = CdrLayout(
        store,
        TF_MESSAGE,
        constants={
            "transforms.header.frame_id": [parent for parent, _ in frames],
            "transforms.child_frame_id": [child for _, child in frames],
        },
        sequence_lengths={"transforms": len(frames)},
    )
    columns = split_stamps(stamps_ns, stamp_columns(layout))
    for k, path in enumerate(_POSE_LEAVES):
        columns[path] = poses[:, :, k]
    return layout.encode(columns, len(stamps_ns))


__all__ = [
    "ROBOT_DESCRIPTION",
    "SCENE_TOPICS",
    "TF",
    "TF_STATIC",
    "Scene",
    "encode_scene",
]
