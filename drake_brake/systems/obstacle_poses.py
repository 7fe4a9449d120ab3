"""ObstaclePoses: the poses of the moving obstacles' parts, for SceneGraph, as functions of time."""

from __future__ import annotations

from collections.abc import Sequence

from pydrake.common.value import AbstractValue
from pydrake.geometry import FrameId, FramePoseVector
from pydrake.systems.framework import LeafSystem

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene.obstacle import Obstacle


class ObstaclePoses(LeafSystem):
    """A geometry source's pose output: every part of every moving obstacle at the context's time.

    .. pydrake_system::

        name: ObstaclePoses
        output_ports:
        - geometry_pose

    ``geometry_pose`` is a FramePoseVector holding, for each obstacle k and each of its parts j,
    the pose in world of the frame ``frame_ids[k][j]`` = ``obstacles[k].geometry_poses(t)[j]``
    (scene/obstacle.py: the motion's offset, the obstacle's pose, the part's pose in it); the
    frames were registered in SceneGraph under this system's source (scene/world.py), each part's
    geometry at the identity in its frame. It depends on time only (no state, no input): the
    simulated world and the safety layer's model each have one, the trigger's Clearance reads its
    own at the time it asks for (distance/rows.py).
    """

    def __init__(self, *, obstacles: Sequence[Obstacle], frame_ids: Sequence[Sequence[FrameId]]):
        super().__init__()
        if len(obstacles) != len(frame_ids):
            raise DrakeBrakeError(
                f"ObstaclePoses: one list of frames per obstacle ({len(obstacles)}), "
                f"got {len(frame_ids)}"
            )
        for obstacle, frames in zip(obstacles, frame_ids, strict=True):
            if len(frames) != len(obstacle.parts()):
                raise DrakeBrakeError(
                    f"ObstaclePoses: obstacle '{obstacle.name}' has {len(obstacle.parts())} "
                    f"parts, got {len(frames)} frames"
                )
        self.obstacles = list(obstacles)
        self.frame_ids = [list(f) for f in frame_ids]
        self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc,
            prerequisites_of_calc={self.time_ticket()},
        )

    def _calc(self, context, output) -> None:
        t = context.get_time()
        poses = FramePoseVector()
        for obstacle, frames in zip(self.obstacles, self.frame_ids, strict=True):
            for frame, X_WG in zip(frames, obstacle.geometry_poses(t), strict=True):
                poses.set_value(frame, X_WG)
        output.set_value(poses)
