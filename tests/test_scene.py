"""The scene: obstacle types and their checks, and a new obstacle type in one file (a toy one,
defined here) running in a scenario. How far the robot is from them: tests/test_clearance.py."""

import dataclasses

import numpy as np
import pytest
from pydrake.geometry import Cylinder
from pydrake.math import RigidTransform

from drake_brake.errors import DrakeBrakeError
from drake_brake.scene import (
    OBSTACLE_TYPES,
    Box,
    Obstacle,
    Plane,
    Sphere,
    register_obstacle,
    unregister_obstacle,
)


@pytest.mark.parametrize(
    "obstacle, match",
    [
        (Sphere(radius=-0.1), r"obst\.radius must be in \(0, 100\] m, got -0\.1"),
        (Sphere(radius=1e308), r"obst\.radius must be in \(0, 100\] m, got 1e\+308"),
        (Sphere(center=[0, 0, 1e308]), r"obst\.center must have every coordinate in \[-100, 100\]"),
        (Sphere(center=[0, 0]), r"obst\.center must be 3 finite numbers"),
        (Box(size=[0.1, 0, 0.1]), r"obst\.size\[1\] must be in \(0, 100\] m, got 0"),
        (Box(size=[1e308, 1, 1]), r"obst\.size\[0\] must be in \(0, 100\] m, got 1e\+308"),
        (Box(center=[-101, 0, 0]), r"obst\.center must have every coordinate in \[-100, 100\]"),
        (Plane(normal=[0, 0, 0]), r"obst\.normal must be non-zero"),
        (Plane(normal=[0, 0, 1e308]), r"obst\.normal must be non-zero and of finite length"),
        (Plane(point=[0, 0, -1e308]), r"obst\.point must have every coordinate in \[-100, 100\]"),
        (Plane(extent=0.0), r"obst\.extent must be in \(0, 100\] m"),
        (Sphere(name=""), r"obst\.name must be non-empty"),
    ],
)
def test_obstacle_checks_name_the_field(obstacle, match):
    with pytest.raises(DrakeBrakeError, match=match):
        obstacle.check("obst")


# --- a new obstacle type is one file: a toy one, defined here ---------------------------------


@dataclasses.dataclass
class Pillar(Obstacle):
    """A vertical cylinder standing on the floor."""

    name: str = "pillar"
    base: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m
    radius: float = 0.05  # m
    height: float = 1.0  # m

    def check(self, field: str) -> None:
        if not self.radius > 0:
            raise DrakeBrakeError(f"{field}.radius must be > 0 m, got {self.radius}")
        super().check(field)

    def X_WO(self, t: float = 0.0) -> RigidTransform:
        return RigidTransform(np.asarray(self.base, dtype=float))

    def collision_shape(self):
        return Cylinder(self.radius, self.height), RigidTransform([0.0, 0.0, self.height / 2])


@pytest.fixture
def pillar():
    register_obstacle(Pillar)
    yield Pillar
    unregister_obstacle(Pillar)
    assert "Pillar" not in OBSTACLE_TYPES


def test_a_toy_obstacle_type_runs_in_a_scenario(pillar):
    from drake_brake.runner import run
    from drake_brake.scenario import load_scenario

    # A pillar where the sphere scenario's flange passes (joint 1 = 0 puts it at x = -0.4 m).
    override = (
        "scene: {obstacles: [!Pillar {base: [-0.4, 0.0, 0.3], radius: 0.05, height: 0.6}]}\n"
        "duration: 2.6"
    )
    scenario = load_scenario("sphere", override=override)
    assert isinstance(scenario.scene.obstacles[0], Pillar)
    with pytest.raises(DrakeBrakeError, match=r"scene\.obstacles\[0\]\.radius must be > 0 m"):
        load_scenario("sphere", override="scene: {obstacles: [!Pillar {radius: -1}]}")
    result = run(scenario)
    assert result.summary["braked"]
    assert not result.summary["collided"]
    # The trigger's d̂ came from the pillar: it fired at ε (one tick's approach below at most).
    assert result.summary["predicted_distance_at_trigger_m"] == pytest.approx(0.05, abs=3e-3)
    unguarded = run(load_scenario("sphere", override=override + "\nbraking_enabled: false"))
    assert unguarded.summary["collided"]
