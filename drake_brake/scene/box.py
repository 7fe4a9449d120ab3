"""!Box: a cuboid fixed in the world, any orientation."""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses

import numpy as np
from matplotlib.patches import Rectangle
from pydrake.geometry import Box as BoxShape
from pydrake.math import RigidTransform, RollPitchYaw

from drake_brake.checks import check_point, check_size, check_vector
from drake_brake.scene.obstacle import PLOT_STYLE, Obstacle, register_obstacle


def _vec(*values: float):
    return dataclasses.field(default_factory=lambda: list(values))


@register_obstacle
@dataclasses.dataclass
class Box(Obstacle):
    name: str = "box"
    center: list[float] = _vec(0.0, 0.0, 0.0)  # m, world frame
    size: list[float] = _vec(0.1, 0.1, 0.1)  # m, full edge lengths, each in (0, 100]
    rpy: list[float] = _vec(0.0, 0.0, 0.0)  # rad, roll-pitch-yaw of the box in world

    def check(self, field: str) -> None:
        check_point(f"{field}.center", self.center)
        check_vector(f"{field}.rpy", self.rpy)
        check_vector(f"{field}.size", self.size)
        for i, edge in enumerate(self.size):
            check_size(f"{field}.size[{i}]", edge)
        super().check(field)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        return RigidTransform(RollPitchYaw(self.rpy), np.asarray(self.center, dtype=float))

    def collision_shape(self):
        return BoxShape(*self.size), RigidTransform()

    def draw(self, ax, axes, *, center, reach) -> None:
        # Axis-aligned footprint (rpy ignored in the drawing).
        i, j = axes
        w, h = self.size[i], self.size[j]
        xy = (self.center[i] - w / 2, self.center[j] - h / 2)
        ax.add_patch(Rectangle(xy, w, h, **PLOT_STYLE))
