"""!Sphere: a ball fixed in the world."""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses

import numpy as np
from matplotlib.patches import Circle
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform

from drake_brake.checks import check_point, check_size
from drake_brake.scene.obstacle import PLOT_STYLE, Obstacle, register_obstacle


@register_obstacle
@dataclasses.dataclass
class Sphere(Obstacle):
    name: str = "sphere"
    center: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, world
    radius: float = 0.1  # m, in (0, 100]

    def check(self, field: str) -> None:
        check_point(f"{field}.center", self.center)
        check_size(f"{field}.radius", self.radius)
        super().check(field)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        return RigidTransform(np.asarray(self.center, dtype=float))

    def collision_shape(self):
        return SphereShape(self.radius), RigidTransform()

    def draw(self, ax, axes, *, center, reach) -> None:
        i, j = axes
        ax.add_patch(Circle((self.center[i], self.center[j]), self.radius, **PLOT_STYLE))
