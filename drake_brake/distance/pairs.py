"""The pairs the distance layer measures, and what measures each one exactly.

A pair is one robot geometry against one obstacle geometry: never two robot geometries (Drake
1.51 can loop forever on some capsule–capsule pairs) and never one the model's collision filters
exclude (the plant filters geometry welded to the world, the robot's base, against anchored
geometry: a fixed base cannot brake away from anything). Each pair's signed distance comes from
whichever engine is exact for it:

- a pair with a sphere on either side: SceneGraph's ComputeSignedDistancePairClosestPoints
  (analytic in Drake);
- every other pair (cylinder, capsule, box, ellipsoid against box, cylinder, half-space, ...):
  coal (shapes.measured_by_coal says why). coal agrees with the closed forms to 1e-9 m.

Every pair is measured once when the set is built, so a shape pair no engine can measure is
refused then, naming both geometries, not while the trigger runs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
from pydrake.geometry import GeometryId, Role, SceneGraphInspector

from drake_brake.distance.shapes import (
    coal_geometry,
    distance_request,
    measured_by_coal,
    penetration_request,
)
from drake_brake.errors import DrakeBrakeError


@dataclass(frozen=True)
class GeometryPair:
    """One robot geometry against one obstacle geometry."""

    robot: GeometryId
    obstacle: GeometryId


class CoalEngine:
    """coal's signed distance of pairs whose shapes it measures exactly."""

    def __init__(self):
        self._request = distance_request()
        self._penetration = penetration_request()

    def distance(self, shapes: tuple, X_R: coal.Transform3s, X_O: coal.Transform3s) -> float:
        """m, signed: the pair's (robot shape, obstacle shape) posed at X_R, X_O."""
        args = (shapes[0], X_R, shapes[1], X_O)
        d = coal.distance(*args, self._request, coal.DistanceResult())
        if d < 0.0:  # a penetration: its depth with the looser EPA (shapes.penetration_request)
            d = coal.distance(*args, self._penetration, coal.DistanceResult())
        return d

    def witnesses(self, shapes: tuple, X_R, X_O) -> tuple[float, object, object]:
        """(distance, p_WR, p_WO): the distance and its witness points, in world."""
        result = coal.DistanceResult()
        args = (shapes[0], X_R, shapes[1], X_O)
        d = coal.distance(*args, self._request, result)
        if d < 0.0:
            result = coal.DistanceResult()
            d = coal.distance(*args, self._penetration, result)
        return d, result.getNearestPoint1(), result.getNearestPoint2()


def find_pairs(
    inspector: SceneGraphInspector, robot_all: set, robot_selected: Sequence[GeometryId]
) -> list[GeometryPair]:
    """(robot, obstacle) pairs: each selected robot geometry against every proximity geometry not
    on the robot (`robot_all`), unless the collision filters exclude the pair."""
    proximity = set(inspector.GetAllGeometryIds(Role.kProximity))
    obstacles = sorted(proximity - robot_all, key=lambda g: g.get_value())
    return [
        GeometryPair(r, o)
        for r in robot_selected
        for o in obstacles
        if not inspector.CollisionFiltered(r, o)
    ]


def coal_shapes(inspector: SceneGraphInspector, pairs: Sequence[GeometryPair]) -> list:
    """Per pair: (robot shape, obstacle shape) as coal geometry where coal measures it, else None
    (SceneGraph does)."""
    out = []
    for p in pairs:
        a, b = inspector.GetShape(p.robot), inspector.GetShape(p.obstacle)
        out.append((coal_geometry(a), coal_geometry(b)) if measured_by_coal(a, b) else None)
    return out


def check_supported(inspector: SceneGraphInspector, query_object, pairs, coal_of) -> None:
    """Queries every SceneGraph pair once: an unsupported shape pair fails here, naming both."""
    for p, shapes in zip(pairs, coal_of, strict=True):
        if shapes is not None:
            continue
        try:
            query_object.ComputeSignedDistancePairClosestPoints(p.robot, p.obstacle)
        except RuntimeError as e:
            a, b = inspector.GetShape(p.robot), inspector.GetShape(p.obstacle)
            raise DrakeBrakeError(
                f"Clearance: no signed distance between robot geometry "
                f"'{inspector.GetName(p.robot)}' ({type(a).__name__}) and obstacle "
                f"'{inspector.GetName(p.obstacle)}' ({type(b).__name__}); Drake said: {e}"
            ) from e
