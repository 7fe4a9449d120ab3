"""distance/robot_poses.py: the robot's geometries posed by the compiled chain are SceneGraph's, and
a plant the chain does not model gets none (SceneGraph poses it)."""

import math

import numpy as np
import pytest
from pydrake.geometry import ProximityProperties, SceneGraph, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import DiagramBuilder

from drake_brake.distance.robot_poses import robot_poses
from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import Person


@pytest.fixture(scope="module")
def clearance(obstacle_clearance):
    return obstacle_clearance([Person(position=[-0.9, 0.1], reach_times=[0.0, 1.0])])[1]


def test_the_kernels_poses_are_scenegraphs(clearance):
    poses = clearance._robot_poses
    assert poses is not None  # the LWR is a chain of revolute joints: compiled
    geometries = [g for _, g in clearance._poses.robot]
    assert len(geometries) >= 7
    query_object = clearance._query_port.Eval(clearance._sg_context)
    out = np.empty((len(geometries), 3, 4))
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-2.5, 2.5, 7)
        clearance.plant.SetPositions(clearance._plant_context, q)
        poses.into(q, out)
        for f, g in enumerate(geometries):
            expected = query_object.GetPoseInWorld(g).GetAsMatrix34()
            np.testing.assert_allclose(out[f], expected, rtol=0, atol=1e-12)


def test_a_configuration_not_finite_poses_nothing_finite_and_a_bad_shape_is_refused(clearance):
    poses = clearance._robot_poses
    out = np.empty((len(clearance._poses.robot), 3, 4))
    q = np.zeros(7)
    q[3] = math.nan
    poses.into(q, out)
    assert np.isnan(out[-1]).any()  # the geometries past joint 4 (the hand's)
    assert math.isnan(clearance.distance(q))  # NaN poses: no order, the trigger brakes
    assert math.isnan(clearance.distance(q, offset=np.zeros(len(clearance.pairs))))
    with pytest.raises(DrakeBrakeError, match=r"RobotPoses: q must have shape \(7,\), got \(6,\)"):
        poses.into(np.zeros(6), out)


def test_a_plant_the_chain_does_not_model_gets_none():
    """A free-floating body (no revolute joint moves it): SceneGraph poses it instead."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    assert isinstance(scene_graph, SceneGraph)
    inertia = SpatialInertia(1.0, np.zeros(3), UnitInertia.SolidSphere(0.1))
    body = plant.AddRigidBody("ball", inertia)
    g = plant.RegisterCollisionGeometry(
        body, RigidTransform(), Sphere(0.1), "ball", ProximityProperties()
    )
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    query_object = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    plant_context = plant.GetMyMutableContextFromRoot(context)
    inspector = scene_graph.model_inspector()
    assert robot_poses(plant, plant_context, query_object, inspector, [g]) is None


def test_building_them_leaves_the_plants_positions_as_they_were(clearance):
    plant, context = clearance.plant, clearance._plant_context
    q = np.linspace(-0.5, 0.5, 7)
    plant.SetPositions(context, q)
    query_object = clearance._query_port.Eval(clearance._sg_context)
    inspector = clearance.scene_graph.model_inspector()
    geometries = [g for _, g in clearance._poses.robot]
    assert robot_poses(plant, context, query_object, inspector, geometries) is not None
    np.testing.assert_array_equal(plant.GetPositions(context), q)
