"""distance/lever_arms.py: no monitored point outboard of a joint is farther from its axis than
the joint's lever arm (sampled over the LWR's configurations), a prismatic joint's is 1 m/m, a
tool's hull counts; joints and shapes the bound cannot cover are refused by name."""

import numpy as np
import pytest
from pydrake.geometry import Convex, Cylinder, HalfSpace, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_brake.distance.lever_arms import lever_arms
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import make_parser
from drake_brake.scene import Sphere as SphereObstacle

SPHERE = SphereObstacle(center=[-0.4, 0.0, 0.7], radius=0.1)  # thesis Table 6.1


@pytest.fixture(scope="module")
def sphere_world(obstacle_clearance):
    return obstacle_clearance([SPHERE])[1]


def geometry_points(shape, X_WG, rng, k=40):
    """k points on the surface of a robot geometry (sphere or cylinder) posed at X_WG."""
    u = rng.normal(size=(k, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    if isinstance(shape, Cylinder):
        phi, z = rng.uniform(0, 2 * np.pi, k), rng.uniform(-0.5, 0.5, k) * shape.length()
        z[: k // 2] = np.sign(z[: k // 2]) * 0.5 * shape.length()  # rims: the farthest points
        local = np.column_stack([shape.radius() * np.cos(phi), shape.radius() * np.sin(phi), z])
    else:  # Sphere
        local = shape.radius() * u
    return (X_WG.rotation().matrix() @ local.T).T + X_WG.translation()


def test_lever_arms_bound_the_distance_from_each_axis(sphere_world):
    """No point of the monitored geometry outboard of a joint is farther from its axis than the
    joint's lever arm, over random configurations."""
    c = sphere_world
    plant, inspector = c.plant, c.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    joints = sorted(
        (plant.get_joint(j) for j in plant.GetJointIndices(c.robot_instance)),
        key=lambda j: j.position_start(),
    )
    joints = [j for j in joints if j.num_positions() == 1]
    outboard = [set(plant.GetBodiesKinematicallyAffectedBy([j.index()])) for j in joints]
    geometries = {p.robot for p in c.pairs}
    rng = np.random.default_rng(8)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    observed = np.zeros(len(joints))
    for q in rng.uniform(lo, hi, (100, 7)):
        plant.SetPositions(context, q)
        for g in geometries:
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
            X_WG = plant.EvalBodyPoseInWorld(context, body) @ inspector.GetPoseInFrame(g)
            points = geometry_points(inspector.GetShape(g), X_WG, rng)
            for i, joint in enumerate(joints):
                if body.index() not in outboard[i]:
                    continue
                X_WC = plant.EvalBodyPoseInWorld(context, joint.child_body())
                X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
                o = X_WC @ X_CM.translation()
                a = X_WC.rotation().matrix() @ X_CM.rotation().matrix() @ joint.revolute_axis()
                r = points - o
                rho = np.linalg.norm(r - np.outer(r @ a, a), axis=1)
                observed[i] = max(observed[i], rho.max())
    assert np.all(observed > 0)
    assert np.all(observed <= c.lever_arms + 1e-12), (observed, c.lever_arms)


def test_a_convex_tool_gets_a_lever_arm(obstacle_clearance, tmp_path):
    """A convex mesh on the flange (measured against a sphere by Drake) is bounded by its hull:
    joint 7's lever arm reaches its farthest vertex from the flange axis (0.1 m)."""
    mesh = tmp_path / "tetrahedron.obj"  # 0.1 m edges, 0.1 m past the flange
    mesh.write_text(
        "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )

    def tool(plant, instance):
        link7 = plant.GetBodyByName("lwr_link_7", instance)
        X = RigidTransform([0.0, 0.0, 0.1])
        plant.RegisterCollisionGeometry(link7, X, Convex(str(mesh)), "tool", ProximityProperties())

    _, clearance = obstacle_clearance([SPHERE], extra=tool)
    _, without = obstacle_clearance([SPHERE])
    assert np.all(np.isfinite(clearance.lever_arms))
    assert clearance.lever_arms[6] >= 0.1 > without.lever_arms[6]


# A revolute shoulder about z at the origin, a rail along x 0.5 m out on its arm, a sphere
# (r 0.1 m) on the carriage: the sphere's centre is up to 0.5 + 1 m (the rail's stroke) from
# the shoulder's axis.
SLIDER = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="carriage"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="SHOULDER"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="rail" type="prismatic"><parent link="arm"/><child link="carriage"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>LIMIT</joint>
</robot>
"""
LIMITED = '<limit lower="-1" upper="0.8" effort="1" velocity="1"/>'


def slider(shoulder="revolute", limit=LIMITED, shape=None):
    """(lever arms of the slider's carriage geometry) or the error they raise."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    text = SLIDER.replace("SHOULDER", shoulder).replace("LIMIT", limit)
    (instance,) = make_parser(plant).AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    carriage = plant.GetBodyByName("carriage", instance)
    g = plant.RegisterCollisionGeometry(
        carriage, RigidTransform(), shape or Sphere(0.1), "ball", ProximityProperties()
    )
    plant.Finalize()
    return lever_arms(plant, instance, scene_graph.model_inspector(), [g])


def test_a_prismatic_joint_moves_its_outboard_points_by_its_travel():
    """r = 1 m/m for the rail; the shoulder's reach counts the rail's largest travel (1 m,
    the larger of its limits' magnitudes): 0.5 + 1 + 0.1 m."""
    np.testing.assert_allclose(slider(), [1.6, 1.0], rtol=0, atol=1e-12)


def test_what_the_bound_cannot_cover_is_refused_by_name():
    with pytest.raises(
        DrakeBrakeError,
        match=r"lever arms: prismatic joint 'rail' needs finite position limits, got \(-inf, "
        r"inf\)",
    ):
        slider(limit="")
    with pytest.raises(
        DrakeBrakeError,
        match="lever arms: joint 'shoulder' is planar; the motion bound allows revolute, "
        "prismatic and weld joints",
    ):
        slider(shoulder="planar")
    with pytest.raises(
        DrakeBrakeError,
        match=r"lever arms: robot geometry '.*ball' \(HalfSpace\) is unbounded",
    ):
        slider(shape=HalfSpace())
