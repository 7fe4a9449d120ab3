"""Scenario loading: the shipped files, overrides, and errors that name the field."""

import dataclasses
import shutil

import pytest

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.packages import MODELS_DIR
from drake_brake.scenario import (
    DIAGRAMS_DIR,
    Scenario,
    load_scenario,
    scenario_to_yaml,
    validate_scenario,
)
from drake_brake.scene import Box, Plane, Sphere


def test_default_is_the_sphere_scenario_of_table_6_1():
    s = load_scenario()
    assert s.name == "sphere"
    (sphere,) = s.scene.obstacles
    assert isinstance(sphere, Sphere)
    assert sphere.center == [-0.4, 0.0, 0.7] and sphere.radius == 0.1
    assert s.threshold == 0.05
    assert (s.braking.controller, s.braking.smoothing) == ("simultaneous", "oscillation_check")
    assert s.predictor.name == "varying_inertia"
    assert s.braking_enabled
    assert s.control_period == 0.001


def test_plane_scenario_of_table_6_2():
    s = load_scenario("plane")
    (plane,) = s.scene.obstacles
    assert isinstance(plane, Plane)
    assert plane.point == [0.0, -0.0013, 0.0] and plane.normal == [0.0, 1.0, 0.0]
    assert s.braking.controller == "joint_damping"
    assert s.predictor.name == "constant_inertia"
    assert s.robot.monitored_bodies == ["lwr_link_5", "lwr_link_6", "lwr_link_7"]


def test_every_shipped_scenario_loads():
    files = sorted(DIAGRAMS_DIR.glob("*.yaml"))
    assert {f.stem for f in files} >= {"sphere", "plane", "sphere_constant"}
    for f in files:
        assert load_scenario(f).name


def test_sphere_constant_differs_from_sphere_only_in_the_predictor():
    a, b = load_scenario("sphere"), load_scenario("sphere_constant")
    assert b.predictor.name == "constant_inertia"
    b.predictor = a.predictor
    b.name = a.name
    b.description = a.description
    assert scenario_to_yaml(a) == scenario_to_yaml(b)


def test_override_merges_on_top_of_the_file():
    s = load_scenario("sphere", override="threshold: 0.1\npredictor: {name: constant_inertia}")
    assert s.threshold == 0.1
    assert s.predictor.name == "constant_inertia"
    assert s.predictor.step == 0.01  # kept from the file
    assert s.scene.obstacles[0].radius == 0.1
    assert (
        load_scenario("sphere", override="simulator: {accuracy: 1e-7}").simulator.accuracy == 1e-7
    )
    s = load_scenario("sphere", override="control_period: 0.002")
    assert s.control_period == 0.002


def test_several_obstacle_types():
    s = load_scenario(
        "sphere",
        override="""
scene:
  obstacles:
    - !Sphere {center: [0.5, 0, 0.5], radius: 0.05}
    - !Box {center: [0, 0.6, 0.3], size: [0.2, 0.1, 0.6], rpy: [0, 0, 0.3]}
    - !Plane {point: [0, 0, -0.1], normal: [0, 0, 2]}
""",
    )
    assert [type(o) for o in s.scene.obstacles] == [Sphere, Box, Plane]
    assert s.scene.obstacles[1].rpy == [0.0, 0.0, 0.3]


def test_round_trip_through_yaml():
    s = load_scenario("plane")
    again = load_scenario(text=scenario_to_yaml(s))
    assert scenario_to_yaml(again) == scenario_to_yaml(s)
    assert dataclasses.asdict(again) | {"simulator": None} == dataclasses.asdict(s) | {
        "simulator": None
    }


@pytest.mark.parametrize(
    "override, match",
    [
        ("thresold: 0.1", r"thresold: unknown key; allowed: name, description, robot"),
        (
            "braking: {controler: hypercube}",
            r"braking\.controler: unknown key; allowed: controller",
        ),
        (
            "scene: {obstacles: [!Sphere {center: [0, 0, 0], radius: 0.1, colour: red}]}",
            r"scene\.obstacles\[0\]\.colour: unknown key; allowed: name, motion, center, radius",
        ),
        (
            "scene: {obstacles: [!Cone {radius: 0.1}]}",
            r"scene\.obstacles\[0\]: unknown type !Cone; allowed: !Sphere, !Box, !Plane",
        ),
        (
            "scene: {obstacles: [{radius: 0.1, size: [1, 1, 1]}]}",  # untagged: a Sphere
            r"scene\.obstacles\[0\]\.size: unknown key; allowed: name, motion, center, radius",
        ),
        (
            "scene: {obstacles: [!Sphere {radius: -0.1}]}",
            r"scene\.obstacles\[0\]\.radius must be in \(0, 100\] m, got -0\.1",
        ),
        (
            "scene: {obstacles: [!Sphere {radius: 1.0e308}]}",
            r"scene\.obstacles\[0\]\.radius must be in \(0, 100\] m, got 1e\+308",
        ),
        (
            "scene: {obstacles: [!Box {size: [0.1, 0, 0.1]}]}",
            r"scene\.obstacles\[0\]\.size\[1\] must be in \(0, 100\] m, got 0",
        ),
        (
            "scene: {obstacles: [!Plane {normal: [0, 0, 0]}]}",
            r"scene\.obstacles\[0\]\.normal must be non-zero",
        ),
        (
            "scene: {obstacles: [!Sphere {center: [0, 0]}]}",
            r"scene\.obstacles\[0\]\.center must be 3 finite numbers",
        ),
        ("threshold: -0.01", r"threshold \(ε\) must be ≥ 0 m, got -0\.01"),
        ("threshold: .nan", r"threshold \(ε\) must be ≥ 0 m"),
        ("threshold: abc", r"--scenario-text: threshold: must be a number, got 'abc'"),
        ("motion: {initial: oops}", r"motion\.initial: must be a list, got 'oops'"),
        ("braking: {damping: [1, x]}", r"braking\.damping\[1\]: must be a number, got 'x'"),
        ("braking_enabled: 3", r"braking_enabled: must be true or false, got 3"),
        (
            "braking: {controller: stop_now}",
            r"braking\.controller: unknown 'stop_now'; allowed: joint_damping, hypercube, "
            r"simultaneous",
        ),
        ("braking: {smoothing: magic}", r"braking\.smoothing: unknown 'magic'"),
        ("braking: {control_period: 0.002}", r"braking\.control_period: unknown key"),
        ("simulator: {accuracy: 0.5}", r"simulator\.accuracy must be in \(0, 0\.1\)"),
        ("simulator: {integration_scheme: euler2}", r"simulator\.integration_scheme: unknown"),
        ("simulator: {max_step: 0.1}", r"simulator\.max_step: unknown key; allowed: "),
        (
            "predictor: {name: crystal_ball}",
            r"predictor\.name: unknown 'crystal_ball'; allowed: constant_inertia, varying_inertia, "
            r"exact",
        ),
        ("predictor: {step: 0}", r"predictor\.step must be ≥ 0\.0001 s"),
        ("control_period: 0", r"control_period must be in \[0\.0001, 0\.1\] s"),
        ("predictor: {deadline: maybe}", r"predictor\.deadline: must be true or false"),
        (
            "predictor: {overrun: wait}",
            r"predictor\.overrun: unknown 'wait'; allowed: brake, hold",
        ),
        (
            "predictor: {max_held_ticks: 0}",
            r"predictor\.max_held_ticks must be an integer in \[1, 10\], got 0",
        ),
        (
            "predictor: {max_held_ticks: 11}",
            r"predictor\.max_held_ticks must be an integer in \[1, 10\], got 11",
        ),
        ("predictor: {max_held_ticks: 1.5}", r"predictor\.max_held_ticks: must be an integer"),
        ("predictor: {after_trigger: 1}", r"predictor\.after_trigger: must be true or false"),
        ("predictor: {exact_distance: x}", r"predictor\.exact_distance: must be true or false"),
        ("duration: -1", r"duration must be > 0 s"),
        (
            "duration: 1.0e6",
            r"duration must be ≤ 1e\+06 control periods = 1000 s \(every tick is logged, "
            r"~0\.7 KB each\), got 1000000",
        ),
        ("name: '../x'", r"name must be a non-empty word"),
        ("robot: {model: nowhere.urdf}", r"robot model: no such file 'nowhere\.urdf'"),
        ("scene: {directives: nowhere.dmd.yaml}", r"scene\.directives: no such file"),
        ("visualization: {publish_period: 0}", r"visualization\.publish_period must be > 0 s"),
        (
            "visualization: {ghost_period: 0.0001}",
            r"control_period = 0\.001 s conflicts with visualization\.ghost_period = 0\.0001 s "
            r"\(must be ≥ control_period\): with their values, control_period must be in "
            r"\[0\.0001, 0\.0001\] s",
        ),
        ("visualization: {ghost: maybe}", r"visualization\.ghost: must be true or false"),
        ("robot: [1, 2]", r"robot: must be a mapping of keys"),
        ("threshold: [0.1", r"--scenario-text: not valid YAML"),
        (
            "known: {mass_scale: [1.1, 0.9]}",
            r"known\.mass_scale must be \[lowest, highest\] with 0 < lowest ≤ highest",
        ),
        (
            "truth: {payload: {mass: 0.001, inertia: [0.002, 0.002, 0.002]}}",
            r"truth\.payload\.inertia: its radius of gyration √\(I/m\) = 1\.41 m must be ≤ 0\.5 m",
        ),
        (
            "sensing: {filter: {enabled: kalman}}",
            r"sensing\.filter\.enabled: must be true or false, got 'kalman'",
        ),
        (
            "sensing: {filter: {acceleration_noise: 0}}",
            r"sensing\.filter\.acceleration_noise must be > 0 rad/s² or -1",
        ),
        ("sensing: {filter: {bias_time: -0.1}}", r"sensing\.filter\.bias_time must be > 0 s"),
        ("sensing: {filter: {gain: 0.1}}", r"sensing\.filter\.gain: unknown key; allowed: enabled"),
        ("sensing: {filter: on}", r"sensing\.filter: must be a mapping of keys"),
    ],
)
def test_bad_input_names_the_field(override, match):
    with pytest.raises(DrakeBrakeError, match=match):
        load_scenario("sphere", override=override)


@pytest.mark.parametrize(
    "override, match",
    [
        (
            "motion: {waypoints: [[0, 0, 0, 2.5, 0, 0, 0]], durations: [3.0]}",
            r"motion\.waypoints\[0\]: lwr_a4 = 2\.5 rad is outside the joint limits "
            r"\[-2\.0944, 2\.0944\] rad",
        ),
        (
            "motion: {initial: [0, 0, 0]}",
            r"motion\.initial needs 7 joint angles \(rad\), one per joint, got 3",
        ),
        ("motion: {durations: [0.2]}", r"motion\.durations\[0\] = 0\.2 s is too short"),
        (
            "braking: {controller: joint_damping, damping: [1, 2]}",
            r"braking\.damping: .*7",
        ),
        ("robot: {ee_frame: hand}", r"robot model: no end-effector frame 'hand'"),
        (
            "robot: {monitored_bodies: [lwr_link_9]}",
            r"robot\.monitored_bodies: \['lwr_link_9'\] are not bodies of the robot",
        ),
    ],
)
def test_what_needs_the_robot_is_checked_when_the_diagram_is_built(override, match):
    """Values checked against the robot model: the scenario loads (configuration only), the
    diagram factory, which loads the model once, names the field."""
    scenario = load_scenario("sphere", override=override)
    with pytest.raises(DrakeBrakeError, match=match):
        make_diagram(scenario)


def test_bad_file_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nscene: {obstacles: [!Sphere {radius: -1}]}\n")
    with pytest.raises(DrakeBrakeError, match=r"scene\.obstacles\[0\]\.radius must be in \(0, "):
        load_scenario(path)
    path.write_text("nme: bad\n")
    with pytest.raises(DrakeBrakeError, match=r"bad\.yaml: nme: unknown key"):
        load_scenario(path)


def test_unknown_scenario_lists_the_shipped_ones():
    with pytest.raises(
        DrakeBrakeError,
        match=r"no such file 'moon'; give a path or one of: .*"
        r"plane.*sphere",
    ):
        load_scenario("moon")


def test_validate_catches_values_set_in_code():
    s = load_scenario()
    s.threshold = -1.0
    with pytest.raises(DrakeBrakeError, match=r"threshold"):
        validate_scenario(s)
    s = load_scenario()
    s.simulator.accuracy = 1.0
    with pytest.raises(DrakeBrakeError, match=r"simulator\.accuracy"):
        validate_scenario(s)


def test_the_default_simulator_is_rk2_in_fixed_steps_of_the_control_period():
    sim = Scenario().simulator
    assert (sim.integration_scheme, sim.max_step_size) == ("runge_kutta2", 1e-3)
    assert not sim.use_error_control


def test_robot_package_paths_are_checked_and_reach_the_model(tmp_path):
    with pytest.raises(DrakeBrakeError, match=r"robot.package_paths: '.*nowhere' is not a folder"):
        load_scenario("sphere", override=f"robot: {{package_paths: ['{tmp_path}/nowhere']}}")
    models = tmp_path / "elsewhere"
    shutil.copytree(MODELS_DIR, models)
    override = f"robot: {{model: 'package://mine/lwr4plus.urdf', package_paths: ['mine={models}']}}"
    scenario = load_scenario("sphere", override=override)
    make_diagram(scenario)  # the model and its defaults file found through the package
