"""One table of the shapes the distance layer measures: for each Drake shape, how coal builds it
(None: coal does not measure it), the radius of a sphere about its origin that holds it, and the
segment along its z axis it lies within (the pair lower bounds of segments.py)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import coal
import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, HalfSpace, Mesh, Sphere


def _hull_radius(shape) -> float:
    """Convex and Mesh both hold their (scaled) convex hull."""
    hull = shape.GetConvexHull()
    return max(float(np.linalg.norm(hull.vertex(i))) for i in range(hull.num_vertices()))


@dataclass(frozen=True)
class ShapeEntry:
    coal: Callable | None  # Drake shape -> coal geometry (full lengths, like Drake's)
    radius: Callable  # Drake shape -> m, a sphere about the origin that holds it
    # Drake shape -> m, half length of the z-axis segment the shape lies within, and its radius
    # about that segment (a point and `radius` where no segment is tighter).
    axis: Callable | None = None


SHAPES: dict[type, ShapeEntry] = {
    Sphere: ShapeEntry(lambda s: coal.Sphere(s.radius()), lambda s: s.radius()),
    Box: ShapeEntry(
        lambda s: coal.Box(s.width(), s.depth(), s.height()),
        lambda s: 0.5 * math.sqrt(s.width() ** 2 + s.depth() ** 2 + s.height() ** 2),
    ),
    Cylinder: ShapeEntry(
        lambda s: coal.Cylinder(s.radius(), s.length()),
        lambda s: math.hypot(s.radius(), 0.5 * s.length()),
        lambda s: (0.5 * s.length(), s.radius()),
    ),
    Capsule: ShapeEntry(
        lambda s: coal.Capsule(s.radius(), s.length()),
        lambda s: s.radius() + 0.5 * s.length(),
        lambda s: (0.5 * s.length(), s.radius()),
    ),
    Ellipsoid: ShapeEntry(
        lambda s: coal.Ellipsoid(s.a(), s.b(), s.c()), lambda s: max(s.a(), s.b(), s.c())
    ),
    # z ≤ 0 in its frame; unbounded, so no lower bound ever culls it.
    HalfSpace: ShapeEntry(
        lambda s: coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0), lambda s: math.inf
    ),
    Convex: ShapeEntry(None, _hull_radius),
    Mesh: ShapeEntry(None, _hull_radius),
}


def bounding_radius(shape) -> float:
    """m: the radius of a sphere about the shape's origin that holds it (inf: unbounded or a
    shape this table does not know)."""
    entry = SHAPES.get(type(shape))
    return entry.radius(shape) if entry is not None else math.inf


def axis_of(shape) -> tuple[float, float]:
    """(half length along the shape's z, radius about that segment), m."""
    entry = SHAPES.get(type(shape))
    if entry is not None and entry.axis is not None:
        return entry.axis(shape)
    return 0.0, bounding_radius(shape)


def coal_geometry(shape):
    """coal's geometry for a Drake shape; None where coal does not measure it."""
    entry = SHAPES.get(type(shape))
    return entry.coal(shape) if entry is not None and entry.coal is not None else None


def measured_by_coal(robot_shape, obstacle_shape) -> bool:
    """Whether a pair is measured with coal: both shapes coal knows, neither a sphere (Drake's
    sphere distances are analytic; every other pair it measures with GJK, which over-estimates
    cylinder–box distances, the unsafe direction, and it has none between a HalfSpace and
    anything but a sphere)."""
    return (
        coal_geometry(robot_shape) is not None
        and coal_geometry(obstacle_shape) is not None
        and not isinstance(robot_shape, Sphere)
        and not isinstance(obstacle_shape, Sphere)
    )


def distance_request() -> coal.DistanceRequest:
    """coal's request with GJK/EPA converged to 1e-9 m (its default 1e-6 over-estimates by as
    much: benchmarks/distances.py)."""
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-9
    request.epa_tolerance = 1e-9
    return request


def penetration_request() -> coal.DistanceRequest:
    """coal's request for a penetration's depth: EPA at 1e-6 m. At 1e-9 coal's EPA can return
    -DBL_MAX or a depth ten times too deep on cylinder–cylinder pairs (tests/test_person.py
    holds it to a support-function oracle); only the depth is affected, and a negative distance
    brakes anyway."""
    request = distance_request()
    request.epa_tolerance = 1e-6
    return request
