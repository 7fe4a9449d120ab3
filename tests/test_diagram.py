"""make_diagram: the wiring, the scene geometry, and no contact forces robot–obstacle."""

import numpy as np
import pytest
from pydrake.geometry import Meshcat, Role

import drake_brake.robot
from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model
from drake_brake.runner import collect, make_simulator, run
from drake_brake.scenario import load_scenario
from drake_brake.scene import add_world
from drake_brake.systems.state_estimator import estimate_velocity_sigma

# Joint 1 turned so that the flange sits inside the sphere (its centre at joint 1 = 0).
Q_IN_SPHERE = np.array([0.0, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0])


def _connections(diagram) -> dict[tuple[str, str], tuple[str, str]]:
    """(system, input port) -> (system, output port), by names."""
    out = {}
    for (dst, i), (src, o) in diagram.connection_map().items():
        out[(dst.get_name(), dst.get_input_port(i).get_name())] = (
            src.get_name(),
            src.get_output_port(o).get_name(),
        )
    return out


@pytest.fixture(scope="module")
def sphere():
    return load_scenario("sphere")


@pytest.fixture(scope="module")
def built(sphere):
    return make_diagram(sphere, bypass_io=False)  # with the sensing and actuation systems


def test_systems_and_wiring(built):
    diagram, h = built
    assert {s.get_name() for s in diagram.GetSystems()} >= {
        "nominal_controller",
        "safety_layer",
        "measured_state",
        "actuation_delay",
    }
    assert h.plant.time_step() == 0.0  # continuous: the runner integrates it
    assert h.visualizer is None
    assert set(h.loggers) >= {"state", "actuation", "predicted_distance", "fired"}
    # The safety layer between the nominal controller and the arm, through its ports only: it
    # reads the measured state (the sensing), its torque goes through the actuation delay.
    connections = _connections(diagram)
    plant_name = h.plant.get_name()
    assert connections[("safety_layer", "actuation_nominal")] == ("nominal_controller", "actuation")
    assert connections[("safety_layer", "state")] == ("measured_state", "measured_state")
    assert connections[("nominal_controller", "state")] == ("measured_state", "measured_state")
    assert connections[("actuation_delay", "actuation")] == ("safety_layer", "actuation")
    assert connections[(plant_name, "actuation")] == ("actuation_delay", "delayed_actuation")
    assert connections[("measured_state", "state")] == (plant_name, "state")
    assert h.loggers["state"].get_input_port().size() == 14  # the true state is logged


def test_the_safety_layers_own_wiring(built):
    """Inside the layer: the switch sends the nominal torque until the trigger fires; the
    trigger decides on the predictor's prediction; the braking controller and the predictor
    read the state estimator, which compensates the latency from the switch's command."""
    _, h = built
    inside = _connections(h.layer)
    assert inside[("torque_switch", "fired")] == ("trigger", "fired")
    assert inside[("torque_switch", "braking_actuation")] == ("braking_controller", "actuation")
    assert inside[("trigger", "prediction")] == ("predictor", "prediction")
    assert inside[("braking_controller", "fired")] == ("trigger", "fired")  # the hold's latch
    assert inside[("state_estimator", "command")] == ("torque_switch", "actuation")
    for system in ("braking_controller", "predictor"):
        assert inside[(system, "state")] == ("state_estimator", "estimated_state")


def test_perfect_io_is_wired_without_its_systems(sphere):
    diagram, h = make_diagram(sphere)
    connections = _connections(diagram)
    plant_name = h.plant.get_name()
    assert connections[(plant_name, "actuation")] == ("safety_layer", "actuation")
    assert connections[("nominal_controller", "state")] == (plant_name, "state")
    assert connections[("safety_layer", "state")] == (plant_name, "state")


def test_perfect_sensing_and_actuation_change_nothing(sphere):
    """With every latency, resolution and noise 0 the run is the run without those systems,
    to the digit (Drake's event ordering: consumers at t_k see x(t_k) and the command of t_k
    reaches the plant at t_k, as before); so the default leaves them out."""
    bypassed = run(sphere).summary  # the default: left out
    diagram, h = make_diagram(sphere, bypass_io=False)
    assert h.measured_state is not None and h.actuation_delay is not None
    simulator = make_simulator(diagram, h, sphere)
    simulator.AdvanceTo(sphere.duration)
    with_io = collect(sphere, h, simulator.get_context(), wall_time=0.0).summary
    assert make_diagram(sphere)[1].measured_state is None
    timing = {
        "wall_time_s",
        "real_time_factor",
        "recording",
        "tick_overruns",
        "tick_overruns_cpu",
    } | {k for k in bypassed if k.startswith("prediction_")}
    assert {k: v for k, v in with_io.items() if k not in timing} == {
        k: v for k, v in bypassed.items() if k not in timing
    }
    # The shipped sphere on the drive-train arm, as measured.
    assert with_io["trigger_time_s"] == 0.536
    assert round(with_io["final_distance_m"], 4) == 0.0500


def test_bypass_is_only_for_perfect_io(sphere):
    noisy = load_scenario("sphere", override="sensing: {velocity_noise: 0.01}")
    with pytest.raises(DrakeBrakeError, match="bypass_io: only for perfect sensing"):
        make_diagram(noisy, bypass_io=True)


def test_controller_and_predictor_share_one_law_at_the_control_period():
    s = load_scenario("sphere", override="control_period: 0.002")
    _, h = make_diagram(s)
    law = h.braking.law
    assert h.predictor.predictor.law is law
    assert law.control_period == 0.002
    assert h.braking.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.002


def test_braking_disabled_leaves_the_nominal_controller_alone(sphere):
    s = load_scenario("sphere", override="braking_enabled: false")
    diagram, h = make_diagram(s)
    assert h.trigger is None and h.predictor is None and h.braking is None and h.switch is None
    connections = _connections(diagram)
    assert connections[(h.plant.get_name(), "actuation")] == ("nominal_controller", "actuation")
    assert h.estimator is None


def test_the_arm_passes_through_obstacles_but_distances_see_them(built, sphere):
    """No contact force robot–obstacle in the simulated plant; the Clearance, on the safety
    layer's model of the scene, measures the penetration."""
    diagram, h = built
    context = diagram.CreateDefaultContext()
    plant_context = h.plant.GetMyMutableContextFromRoot(context)
    h.plant.SetPositions(plant_context, Q_IN_SPHERE)
    query = h.scene_graph.get_query_output_port().Eval(h.scene_graph.GetMyContextFromRoot(context))
    assert query.ComputePointPairPenetration() == []
    contact = h.plant.get_contact_results_output_port().Eval(plant_context)
    assert contact.num_point_pair_contacts() == 0
    assert contact.num_hydroelastic_contacts() == 0
    assert h.clearance.distance(Q_IN_SPHERE) < -0.05  # the flange is deep inside the sphere


def test_one_robot_model_one_law_for_every_system(built):
    """The controllers, the law and the predictor share the safety model's robot; the robot
    model is parsed twice in all (the simulated world and the safety model)."""
    _, h = built
    assert h.braking.law is h.law
    assert h.predictor.predictor.law is h.law
    assert h.predictor.predictor.robot is h.robot
    assert h.trigger.bound.clearance is h.clearance
    assert h.robot.plant is not h.plant  # the simulated arm is not the model


def test_the_robot_model_is_parsed_twice(sphere, monkeypatch):
    calls = []
    make_parser = drake_brake.robot.make_parser

    def counting(plant, **kwargs):
        calls.append(plant)
        return make_parser(plant, **kwargs)

    monkeypatch.setattr(drake_brake.robot, "make_parser", counting)
    make_diagram(sphere)
    assert len(calls) == 2


def test_both_worlds_hold_the_same_geometry(sphere):
    from pydrake.systems.framework import DiagramBuilder

    worlds = [
        add_world(
            DiagramBuilder(),
            model=sphere.robot.model,
            base_frame="",
            obstacles=sphere.scene.obstacles,
            robot_pushed=p,
        )
        for p in (False, True)
    ]
    names = []
    for w in worlds:
        inspector = w.scene_graph.model_inspector()
        names.append(sorted(inspector.GetName(g) for g in inspector.GetAllGeometryIds()))
    assert names[0] == names[1]
    assert any("sphere" in n for n in names[0])
    # The simulated world (robot_pushed False) has no contact: no geometry keeps the role.
    sim, model = (w.scene_graph.model_inspector() for w in worlds)
    assert sim.GetAllGeometryIds(Role.kProximity) == []
    assert any("sphere" in model.GetName(g) for g in model.GetAllGeometryIds(Role.kProximity))


def test_several_obstacles_at_once():
    """The distance to a scene is the minimum over its obstacles."""
    obstacles = {
        "sphere": "!Sphere {center: [-0.4, 0, 0.7], radius: 0.1}",
        "box": "!Box {center: [0.3, 0.5, 0.6], size: [0.2, 0.2, 0.2], rpy: [0, 0, 0.5]}",
        "plane": "!Plane {point: [0, 0, 0.2], normal: [0, 0, -1]}",  # a ceiling at 0.2 m
    }
    override = "robot: {monitored_bodies: [lwr_link_4, lwr_link_5, lwr_link_6, lwr_link_7]}\n"
    single = {}
    q = np.array([0.4, 0.3, 0.0, -1.0, 0.0, 0.5, 0.0])
    for name, text in obstacles.items():
        s = load_scenario("sphere", override=override + f"scene: {{obstacles: [{text}]}}")
        single[name] = make_model(s).clearance.distance(q)
    everything = ", ".join(obstacles.values())
    s = load_scenario("sphere", override=override + f"scene: {{obstacles: [{everything}]}}")
    clearance = make_model(s).clearance
    assert clearance.distance(q) == pytest.approx(min(single.values()), abs=1e-12)
    assert single["plane"] < 0  # the forearm is above the 0.2 m ceiling: inside it
    assert single["sphere"] > 0 and single["box"] > 0


def test_directives_scene_equals_the_scenario_sphere(sphere):
    s = load_scenario(
        "sphere",
        override="scene: {obstacles: [], directives: "
        "package://drake_brake_models/scenes/sphere_obstacle.dmd.yaml}",
    )
    from_directives = make_model(s).clearance
    from_scenario = make_model(sphere).clearance
    for a1 in (-0.6, -0.3, 0.0):
        q = Q_IN_SPHERE.copy()
        q[0] = a1
        assert from_directives.distance(q) == pytest.approx(from_scenario.distance(q), abs=1e-12)


def test_meshcat_adds_the_visualizer(sphere):
    s = load_scenario("sphere", override="braking_enabled: false")
    diagram, h = make_diagram(s, meshcat=Meshcat())
    assert h.visualizer is not None
    assert h.visualizer in list(diagram.GetSystems())


def test_braking_without_obstacles_is_refused():
    s = load_scenario("sphere", override="scene: {obstacles: []}")
    with pytest.raises(DrakeBrakeError, match=r"scene: nothing to brake for"):
        make_diagram(s)
    # The motion alone runs.
    s = load_scenario("sphere", override="{scene: {obstacles: []}, braking_enabled: false}")
    _, h = make_diagram(s)
    assert h.clearance.distance(Q_IN_SPHERE) == np.inf


def test_directives_models_must_be_welded(tmp_path):
    sdf = tmp_path / "ball.sdf"
    sdf.write_text(
        "<?xml version='1.0'?><sdf version='1.9'><model name='ball'><link name='ball'>"
        "<collision name='c'><geometry><sphere><radius>0.1</radius></sphere></geometry>"
        "</collision></link></model></sdf>"
    )
    dmd = tmp_path / "free.dmd.yaml"
    dmd.write_text(f"directives:\n- add_model:\n    name: ball\n    file: file://{sdf}\n")
    s = load_scenario("sphere", override=f"scene: {{obstacles: [], directives: '{dmd}'}}")
    with pytest.raises(DrakeBrakeError, match=r"scene\.directives: every model must be welded"):
        make_diagram(s)


def test_a_model_welded_to_the_robot_is_refused(tmp_path):
    """A tool welded to the flange moves with the arm: counted as an obstacle it would fire the
    trigger at once, and the predictor's plant would not carry it. Refused, with its name."""
    sdf = tmp_path / "tool.sdf"
    sdf.write_text(
        "<?xml version='1.0'?><sdf version='1.9'><model name='tool'><link name='tip'>"
        "<inertial><mass>0.1</mass></inertial>"
        "<collision name='c'><geometry><sphere><radius>0.03</radius></sphere></geometry>"
        "</collision></link></model></sdf>"
    )
    dmd = tmp_path / "tool.dmd.yaml"
    dmd.write_text(
        f"directives:\n- add_model:\n    name: tool\n    file: file://{sdf}\n"
        "- add_weld:\n    parent: lwr4plus_drive::lwr_flange\n    child: tool::tip\n"
    )
    s = load_scenario("sphere", override=f"scene: {{directives: '{dmd}'}}")
    with pytest.raises(DrakeBrakeError, match=r"'tool' is attached to the robot \(body 'tip'\)"):
        make_diagram(s)


@pytest.mark.parametrize("name", ["constant_inertia", "varying_inertia", "exact"])
def test_every_predictor_predicts_on_the_safety_model(sphere, name):
    """Each predictor, built by the factory on the safety model's robot (whose plant is
    registered with a SceneGraph), predicts from a moving state without error."""
    s = load_scenario("sphere", override=f"predictor: {{name: {name}}}")
    _, h = make_diagram(s)
    v = np.zeros(7)
    v[0] = 1.0
    result = h.predictor.predict(np.concatenate([Q_IN_SPHERE, v]))
    assert result.error == ""
    assert result.prediction.stop_time > 0


def test_the_hold_latches_within_the_estimates_own_noise():
    """The hold's latch speed per joint (latch_velocity): rest_velocity plus 3σ of the
    estimate's velocity error, the filter's over the latency (estimate_velocity_sigma), well
    below the raw measurement's 3σ_v that let it latch on a moving arm; the raw σ_v without the
    filter; rest_velocity without noise. The range's end paths end at the least of them."""
    real = load_scenario("sphere_real")
    _, h = make_diagram(real)
    est = h.estimator
    sigma = estimate_velocity_sigma(real.control_period, 2, est.observer)
    rest = h.braking.rest_velocity
    np.testing.assert_allclose(rest, real.rest_velocity + 3.0 * sigma, rtol=1e-12)
    assert np.all(rest < 0.3 * (real.rest_velocity + 3.0 * real.sensing.velocity_noise))
    ends = h.predictor.predictor.ends
    assert all(end.latch.rest_velocity == np.min(rest) for end in ends)
    raw = make_diagram(load_scenario("sphere_real", override="sensing: {filter: {enabled: false}}"))
    np.testing.assert_allclose(raw[1].braking.rest_velocity, 0.01 + 3.0 * 0.05)
    quiet = "sensing: {position_noise: 0.0, velocity_noise: 0.0, position_resolution: 0.0}"
    _, h = make_diagram(load_scenario("sphere_real", override=quiet))
    np.testing.assert_array_equal(h.braking.rest_velocity, np.full(7, real.rest_velocity))
