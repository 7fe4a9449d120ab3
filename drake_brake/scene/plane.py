"""!Plane: a half-space fixed in the world, e.g. a table top or a wall."""

# No `from __future__ import annotations`: yaml_load_typed reads the field types at runtime.
import dataclasses

import numpy as np
from pydrake.geometry import Box as BoxShape
from pydrake.geometry import HalfSpace
from pydrake.math import RigidTransform

from drake_brake.checks import check_point, check_size, check_vector
from drake_brake.errors import DrakeBrakeError
from drake_brake.scene.obstacle import Obstacle, register_obstacle

VISUAL_THICKNESS = 0.004  # m, the drawn slab under the plane (illustration only)


def _vec(*values: float):
    return dataclasses.field(default_factory=lambda: list(values))


@register_obstacle
@dataclasses.dataclass
class Plane(Obstacle):
    """A half-space: the obstacle is the side the normal points away from (e.g. the thesis'
    y = −0.0013 with free side y > −0.0013: point [0, −0.0013, 0], normal [0, 1, 0]).
    Meshcat draws a thin square slab `extent` wide for it."""

    name: str = "plane"
    point: list[float] = _vec(0.0, 0.0, 0.0)  # m, a point of the plane
    normal: list[float] = _vec(0.0, 0.0, 1.0)  # unitless, non-zero; towards the free side
    extent: float = 4.0  # m, in (0, 100], edge of the drawn square (drawing only)

    def check(self, field: str) -> None:
        check_point(f"{field}.point", self.point)
        normal = check_vector(f"{field}.normal", self.normal)
        with np.errstate(over="ignore"):  # 1e308's square overflows: refused below
            length = np.linalg.norm(normal)
        if not 1e-9 < length < np.inf:
            raise DrakeBrakeError(
                f"{field}.normal must be non-zero and of finite length, got {self.normal}"
            )
        check_size(f"{field}.extent", self.extent)
        super().check(field)

    def unit_normal(self) -> np.ndarray:
        n = np.asarray(self.normal, dtype=float)
        return n / np.linalg.norm(n)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        """O on the plane at `point`, z along the normal (the free side is z > 0)."""
        return RigidTransform(HalfSpace.MakePose(self.unit_normal(), self.point))

    def collision_shape(self):
        # Drake 1.51 measures a HalfSpace against a sphere only; the Clearance measures the other
        # shapes against it with coal (clearance.py).
        return HalfSpace(), RigidTransform()

    def visual_shape(self):
        slab = BoxShape(self.extent, self.extent, VISUAL_THICKNESS)
        return slab, RigidTransform([0.0, 0.0, -VISUAL_THICKNESS / 2])

    def draw(self, ax, axes, *, center, reach) -> None:
        """The plane's trace in the view, `reach` either side of the point nearest `center`,
        drawn without rescaling the axes (a plane is unbounded), the obstacle side shaded."""
        i, j = axes
        n = self.unit_normal()
        n2 = np.array([n[i], n[j]])
        if np.linalg.norm(n2) < 1e-9:
            return  # the plane is parallel to this view
        p = np.asarray(self.point, float)
        n2 = n2 / np.linalg.norm(n2)
        # The trace: points x of the view with n2·x = n2·p (offset by the out-of-view part of n).
        out_of_view = sum(n[k] * center[k] for k in range(3) if k not in axes)
        offset = (n @ p - out_of_view) / np.hypot(n[i], n[j])
        c2 = np.array([center[i], center[j]])
        foot = c2 + (offset - n2 @ c2) * n2
        d = np.array([-n2[1], n2[0]])
        ends = np.array([foot - reach * d, foot + reach * d])
        ax.plot(ends[:, 0], ends[:, 1], color="tab:red", lw=2, scalex=False, scaley=False)
        inner = ends - 0.05 * reach * n2
        ax.fill(
            [ends[0, 0], ends[1, 0], inner[1, 0], inner[0, 0]],
            [ends[0, 1], ends[1, 1], inner[1, 1], inner[0, 1]],
            color="tab:red",
            alpha=0.2,
        )
