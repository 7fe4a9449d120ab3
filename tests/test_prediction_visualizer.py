"""The PredictionVisualizer draws what it is given: the ghost at the predicted rest pose, the
flange path, the closest pair, the colour of the trigger's state. What Meshcat receives is
recorded by a Meshcat that notes every transform and property sent to it."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model
from drake_brake.prediction import Prediction
from drake_brake.robot import Robot
from drake_brake.scenario import load_scenario
from drake_brake.systems import PredictionResult, PredictionVisualizer
from drake_brake.systems.prediction_visualizer import (
    PATH_SEGMENTS,
    PREFIX,
    inflated,
    resample,
    segment_pose,
)

SPHERE_CENTER, SPHERE_RADIUS = np.array([-0.4, 0.0, 0.7]), 0.1  # diagrams/sphere.yaml


class NotingMeshcat(Meshcat):
    """A Meshcat that also keeps the last transform and property sent to each path."""

    def __init__(self):
        super().__init__()
        self.transforms, self.properties, self.objects = {}, {}, {}

    def SetObject(self, path, shape, rgba):
        self.objects[path] = shape
        super().SetObject(path, shape, rgba)

    def SetTransform(self, path, X, time_in_recording=None):
        self.transforms[path] = X
        super().SetTransform(path, X, time_in_recording)

    def SetProperty(self, path, prop, value, time_in_recording=None):
        self.properties[(path, prop)] = value
        super().SetProperty(path, prop, value, time_in_recording)


@pytest.fixture(scope="module")
def model():
    return make_model(load_scenario("sphere"))


def braking_path(robot, q0, q_rest, rows=8):
    """A made-up prediction from q0 to rest at q_rest (the system draws what it is given)."""
    s = np.linspace(0.0, 1.0, rows)[:, None]
    q = q0 + s * (q_rest - q0)
    return Prediction(
        t=np.linspace(0.0, 0.1, rows),
        q=q,
        v=np.zeros_like(q),
        stop_time=0.1,
        ee=robot.ee_positions(q),
    )


def drawn(model, result, fired, **options):
    """The system, initialized (objects created, first frame drawn) with fixed inputs."""
    meshcat = NotingMeshcat()
    system = PredictionVisualizer(
        meshcat=meshcat, robot=model.robot, clearance=model.clearance, threshold=0.05, **options
    )
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("prediction").FixValue(context, result)
    system.GetInputPort("fired").FixValue(context, [fired])
    simulator.Initialize()
    return system, meshcat, context


def test_the_ghost_is_at_the_predicted_rest_pose(model):
    q0 = np.array([-0.7, 0.2, 0.0, -1.2, 0.0, 1.3, 0.0])
    q_rest = np.array([-0.3, 0.1, 0.2, -1.4, 0.1, 1.5, 0.3])
    prediction = braking_path(model.robot, q0, q_rest)
    _, meshcat, _ = drawn(model, PredictionResult(prediction), 0.0)
    # Forward kinematics of the rest row on a plant of its own, not the system's.
    oracle = Robot.load()
    context = oracle.plant.CreateDefaultContext()
    oracle.plant.SetPositions(context, q_rest)
    ghost = {p for p in meshcat.transforms if p.count("/") == PREFIX.count("/") + 2}
    ghost = {p for p in ghost if p.startswith(f"{PREFIX}/ghost/")}
    bodies = {p.rsplit("/", 1)[1] for p in ghost}
    assert bodies == {f"lwr_link_{i}" for i in range(8)}  # every body with geometry
    for name in bodies:
        X_expected = oracle.plant.GetBodyByName(name).EvalPoseInWorld(context)
        X_sent = meshcat.transforms[f"{PREFIX}/ghost/{name}"]
        assert X_sent.IsNearlyEqualTo(X_expected, 1e-12), name
    # Not the measured (first) row: the test can tell the two apart.
    oracle.plant.SetPositions(context, q0)
    X_first = oracle.plant.GetBodyByName("lwr_link_7").EvalPoseInWorld(context)
    assert not meshcat.transforms[f"{PREFIX}/ghost/lwr_link_7"].IsNearlyEqualTo(X_first, 1e-3)


def test_the_path_and_the_closest_pair(model):
    q0 = np.array([-0.7, 0.2, 0.0, -1.2, 0.0, 1.3, 0.0])
    q_rest = np.array([-0.2, 0.0, 0.0, -1.4, 0.0, 1.54, 0.0])
    prediction = braking_path(model.robot, q0, q_rest)
    _, meshcat, _ = drawn(model, PredictionResult(prediction), 0.0)
    # The path's segments run from the flange's first predicted point to its last.
    first = meshcat.transforms[f"{PREFIX}/path/0"].translation()
    last = meshcat.transforms[f"{PREFIX}/path/{PATH_SEGMENTS - 1}"].translation()
    points = resample(prediction.ee, PATH_SEGMENTS)
    np.testing.assert_allclose(first, 0.5 * (points[0] + points[1]), atol=1e-12)
    np.testing.assert_allclose(last, 0.5 * (points[-2] + points[-1]), atol=1e-12)
    # The closest pair: on the sphere, as far from the arm as the trigger's d̂ over the path.
    d_hat = min(model.clearance.distances_along(prediction.q))
    p_R = meshcat.transforms[f"{PREFIX}/closest/robot"].translation()
    p_O = meshcat.transforms[f"{PREFIX}/closest/obstacle"].translation()
    assert np.linalg.norm(p_O - SPHERE_CENTER) == pytest.approx(SPHERE_RADIUS, abs=1e-9)
    assert d_hat < 0  # this path goes into the sphere: the pair is as deep apart
    assert np.linalg.norm(p_R - p_O) == pytest.approx(-d_hat, abs=1e-9)
    assert meshcat.properties[(f"{PREFIX}/closest", "visible")] is True


@pytest.mark.parametrize("fired", [0.0, 1.0])
def test_the_ghost_changes_colour_when_the_trigger_fires(model, fired):
    q0 = np.array([-0.7, 0.2, 0.0, -1.2, 0.0, 1.3, 0.0])
    prediction = braking_path(model.robot, q0, q0 + 0.1)
    _, meshcat, _ = drawn(model, PredictionResult(prediction), fired)
    for i in range(8):
        body = f"{PREFIX}/ghost/lwr_link_{i}"
        assert meshcat.properties[(f"{body}/armed", "visible")] is (fired == 0.0)
        assert meshcat.properties[(f"{body}/fired", "visible")] is (fired == 1.0)


def test_no_prediction_hides_the_ghost(model):
    _, meshcat, _ = drawn(model, PredictionResult(None, "the predictor raised"), 1.0)
    for part in ("ghost", "path", "closest"):
        assert meshcat.properties[(f"{PREFIX}/{part}", "visible")] is False
    # No body was posed (only the shapes' fixed offsets in their bodies were sent).
    assert f"{PREFIX}/ghost/lwr_link_7" not in meshcat.transforms


def test_the_shell_is_the_obstacle_grown_by_epsilon(model):
    prediction = braking_path(model.robot, np.zeros(7), np.zeros(7))
    _, meshcat, _ = drawn(model, PredictionResult(prediction), 0.0, ghost=False)
    np.testing.assert_allclose(
        meshcat.transforms[f"{PREFIX}/shell/0"].translation(), SPHERE_CENTER, atol=1e-12
    )
    assert meshcat.HasPath(f"{PREFIX}/shell/0")
    assert not meshcat.HasPath(f"{PREFIX}/ghost")  # ghost: false draws the shell alone
    _, meshcat, _ = drawn(model, PredictionResult(prediction), 0.0, shell=False)
    assert not meshcat.HasPath(f"{PREFIX}/shell")


def test_a_plane_s_shell_is_its_drawn_square_moved_out_by_epsilon():
    scenario = load_scenario("plane")
    model = make_model(scenario)
    prediction = braking_path(model.robot, np.zeros(7), np.zeros(7))
    _, meshcat, _ = drawn(model, PredictionResult(prediction), 0.0, ghost=False)
    (plane,) = scenario.scene.obstacles
    shell = meshcat.objects[f"{PREFIX}/shell/0"]
    assert (shell.width(), shell.depth()) == (plane.extent, plane.extent)
    # Its centre: ε from the plane, on the free side (the plane's normal).
    normal = np.asarray(plane.normal, float) / np.linalg.norm(plane.normal)
    centre = meshcat.transforms[f"{PREFIX}/shell/0"].translation()
    assert (centre - np.asarray(plane.point, float)) @ normal == pytest.approx(0.05, abs=1e-12)


def test_geometry_helpers():
    from pydrake.geometry import Box, Cylinder, HalfSpace, Sphere

    assert inflated(Sphere(0.1), 0.05).radius() == pytest.approx(0.15)
    cylinder = inflated(Cylinder(0.1, 0.4), 0.05)
    assert (cylinder.radius(), cylinder.length()) == pytest.approx((0.15, 0.5))
    box = inflated(Box(0.1, 0.2, 0.3), 0.05)
    assert (box.width(), box.depth(), box.height()) == pytest.approx((0.2, 0.3, 0.4))
    assert isinstance(inflated(HalfSpace(), 0.05), Box)
    points = resample(np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0.0]]), 4)
    np.testing.assert_allclose(points[2], [1, 0, 0])  # half the arc length
    np.testing.assert_allclose(resample(np.zeros((1, 3)), 3), np.zeros((4, 3)))
    X, length = segment_pose(np.array([0, 0, 1.0]), np.array([0, 2.0, 1.0]))
    assert length == pytest.approx(2.0)
    np.testing.assert_allclose(X.rotation().matrix()[:, 2], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(X.translation(), [0, 1, 1])


def test_bad_options_name_the_field(model):
    with pytest.raises(DrakeBrakeError, match=r"visualization\.ghost_period must be > 0 s"):
        PredictionVisualizer(
            meshcat=None, robot=model.robot, clearance=model.clearance, threshold=0.05, period=0
        )


def test_in_the_diagram_only_with_meshcat_and_braking():
    scenario = load_scenario("sphere")
    assert make_diagram(scenario)[1].prediction_visualizer is None
    meshcat = Meshcat()
    assert make_diagram(scenario, meshcat=meshcat)[1].prediction_visualizer is not None
    for override in (
        "braking_enabled: false",
        "visualization: {ghost: false, shell: false}",
    ):
        other = load_scenario("sphere", override=override)
        assert make_diagram(other, meshcat=meshcat)[1].prediction_visualizer is None
