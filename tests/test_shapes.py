"""distance/shapes.py: each shape's axis segment and bounding radius, by hand; which pairs coal
measures."""

import math

import pytest
from pydrake.geometry import (
    Box,
    Capsule,
    Convex,
    Cylinder,
    Ellipsoid,
    HalfSpace,
    MeshcatCone,
    Sphere,
)

from drake_brake.distance.shapes import (
    axis_of,
    bounding_radius,
    coal_geometry,
    distance_request,
    measured_by_coal,
    penetration_request,
)


@pytest.fixture
def tetrahedron(tmp_path):
    """A convex mesh whose farthest vertex is 0.3 m from its origin."""
    mesh = tmp_path / "tetrahedron.obj"
    mesh.write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.3\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    return Convex(str(mesh))


def test_axes_and_bounding_radii_by_hand(tetrahedron):
    cases = [
        (Cylinder(0.1, 0.4), (0.2, 0.1), math.hypot(0.1, 0.2)),
        (Capsule(0.1, 0.4), (0.2, 0.1), 0.3),
        (Box(1, 1, 1), (0.0, 0.5 * math.sqrt(3)), 0.5 * math.sqrt(3)),
        (Sphere(0.2), (0.0, 0.2), 0.2),
        (Ellipsoid(0.1, 0.3, 0.2), (0.0, 0.3), 0.3),
        (tetrahedron, (0.0, 0.3), 0.3),  # its hull's farthest vertex
        (HalfSpace(), (0.0, math.inf), math.inf),  # unbounded: no lower bound culls it
        (MeshcatCone(0.2), (0.0, math.inf), math.inf),  # not in the table: unbounded
    ]
    for shape, axis, radius in cases:
        assert axis_of(shape) == pytest.approx(axis, rel=1e-15), type(shape).__name__
        assert bounding_radius(shape) == pytest.approx(radius, rel=1e-15), type(shape).__name__


def test_coal_measures_pairs_without_a_sphere_of_shapes_it_knows(tetrahedron):
    assert measured_by_coal(Cylinder(0.1, 0.4), Box(1, 1, 1))
    assert measured_by_coal(Capsule(0.1, 0.4), HalfSpace())
    assert not measured_by_coal(Sphere(0.1), Box(1, 1, 1))  # Drake's sphere pairs are analytic
    assert not measured_by_coal(Cylinder(0.1, 0.4), Sphere(0.1))
    assert not measured_by_coal(tetrahedron, Box(1, 1, 1))
    assert coal_geometry(tetrahedron) is None  # coal is not wired for meshes here
    assert coal_geometry(Cylinder(0.1, 0.4)).halfLength == pytest.approx(0.2)
    assert distance_request().gjk_tolerance == distance_request().epa_tolerance == 1e-9
    assert penetration_request().epa_tolerance == 1e-6
