"""gravity.py: the declared ranges' gravity margin bounds the true arm's gravity error at every
configuration, the check of the declared world's weight names the joint, and it is warned of
when the diagram is built."""

import logging

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia

from drake_brake import warnings
from drake_brake.diagram import make_diagram
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.gravity import (
    declared_gravity_margin,
    gravity_check,
    motion_poses,
    reach_bounds,
)
from drake_brake.model import make_model, payload_range_plants
from drake_brake.motion import joint_names
from drake_brake.scenario import load_scenario

RANGES = [
    "",  # sphere_real: 2 kg known as [0, 3] kg
    "{known: {mass_scale: [0.9, 1.1]}, robot: {model: package://drake_brake_models/lwr4plus.urdf}}",
]


@pytest.mark.parametrize("override", RANGES, ids=["payload", "payload_and_scale_data_sheet"])
def test_the_margin_bounds_every_declared_arm_at_every_configuration(override):
    """|g_corner − g_model| at 300 random configurations, every corner of the declared ranges,
    is within declared_gravity_margin per joint; on the shoulder and elbow (which can carry the
    arm stretched out horizontally) the bound is nearly reached; a vertical first joint
    carries no weight."""
    scenario = load_scenario("sphere_real", override=override)
    margin = declared_gravity_margin(scenario)
    model = make_model(scenario).robot
    corners = [Dynamics(p) for p in payload_range_plants(scenario)]
    own = Dynamics(model.plant)
    rng = np.random.default_rng(3)
    lo, hi = model.limits.position_lower, model.limits.position_upper
    worst = np.zeros(model.n)
    zero = np.zeros(model.n)
    for q in rng.uniform(lo, hi, (300, model.n)):
        g = own.terms(q, zero)[2]
        for corner in corners:
            worst = np.maximum(worst, np.abs(corner.terms(q, zero)[2] - g))
    assert np.all(worst <= margin * (1 + 1e-12) + 1e-12), (worst, margin)
    assert margin[0] == 0.0 and worst[0] < 1e-9
    assert np.all(worst[[1, 3]] > 0.9 * margin[[1, 3]]), (worst, margin)


def test_no_range_no_margin():
    scenario = load_scenario("sphere_real", override="known: {payload_mass: [2, 2]}")
    assert declared_gravity_margin(scenario) is None  # the law's default: none


def test_a_joint_that_moves_its_frames_apart_is_refused():
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("slider", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    plant.AddJoint(
        PrismaticJoint("rail", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0], -1.0, 1.0)
    )
    plant.Finalize()
    with pytest.raises(DrakeBrakeError, match="'rail' is a prismatic joint"):
        reach_bounds(plant, body, np.zeros(3))


def test_the_check_takes_the_heaviest_arm_and_names_its_joint():
    """Against the scaled limit and τ_max, over the model and the corners, at the poses."""
    scenario = load_scenario("sphere_real")
    model = make_model(scenario).robot
    corners = payload_range_plants(scenario)
    poses = motion_poses(scenario.motion)
    assert len(poses) == round(sum(scenario.motion.durations) / 0.01) + 1
    tau_limit = 0.5 * model.limits.effort
    check = gravity_check(
        [model.plant, *corners],
        poses,
        tau_limit=tau_limit,
        effort_limit=model.limits.effort,
        joint_names=joint_names(model.plant),
    )
    zero = np.zeros(7)
    weights = np.array(
        [np.abs(Dynamics(p).terms(q, zero)[2]) for p in [model.plant, *corners] for q in poses]
    )
    ratio = weights / tau_limit
    assert check.braking_ratio == pytest.approx(ratio.max())
    assert check.braking_joint == joint_names(model.plant)[np.argmax(ratio.max(axis=0))]
    assert check.effort_ratio == pytest.approx(0.5 * check.braking_ratio)
    # The heaviest arm, the range's 3 kg end, not the model's 1.5 kg.
    model_only = gravity_check(
        [model.plant],
        poses,
        tau_limit=tau_limit,
        effort_limit=model.limits.effort,
        joint_names=joint_names(model.plant),
    )
    assert check.braking_ratio > 1.05 * model_only.braking_ratio


@pytest.fixture
def fresh_log(monkeypatch):
    monkeypatch.setattr(warnings.ONCE, "seen", set())


def _build_warnings(caplog, override: str) -> list[str]:
    scenario = load_scenario("sphere", override=override)
    with caplog.at_level(logging.WARNING, logger="drake_brake.warnings"):
        make_diagram(scenario)
    return [r.getMessage() for r in caplog.records if r.name == "drake_brake.warnings"]


def test_a_declared_world_beyond_the_limits_is_warned_when_built(caplog, fresh_log):
    """Before the run, at the motion's poses: beyond the scaled limit (the brake will use more),
    and beyond τ_max (nothing holds it), naming the joint and the ratio."""
    assert _build_warnings(caplog, "") == []
    (line,) = _build_warnings(caplog, "braking: {limit_scale: 0.1}")
    assert line.startswith("WARNING [gravity_beyond_limit_scale]: gravity at the declared")
    assert "× braking.limit_scale·τ_max on joint lwr_a2 at some pose of the motion" in line
    caplog.clear()
    heavy = (
        "{truth: {payload: {mass: 40.0, com: [0, 0, 0.05], inertia: [0.04, 0.04, 0.04]}}, "
        "known: {payload_mass: [0, 40]}}"
    )
    (line,) = _build_warnings(caplog, heavy)
    assert line.startswith("WARNING [gravity_beyond_effort]: gravity at the declared ranges'")
    assert "× τ_max on joint" in line and "the motors cannot hold the arm there" in line
