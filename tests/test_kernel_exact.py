"""kernel/exact.py against its Python reference: ExactPredictor with compiled=True equals
compiled=False (every smoothing of simultaneous braking, a payload range's world arm with the
hold latch), and what falls back to Python says why."""

import numpy as np
import pytest

from drake_brake.braking import BrakingParams, make_law
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.scenario import load_scenario
from drake_brake.truth import payload_plant


def _law(robot, controller, smoothing, damping=None):
    params = BrakingParams(controller=controller, smoothing=smoothing, limit_scale=0.5)
    return make_law(
        params, effort_limit=robot.limits.effort, control_period=0.001, default_damping=damping
    )


def _assert_same(options, states):
    reference, compiled = ExactPredictor(**options), ExactPredictor(**options, compiled=True)
    assert compiled.kernel_note == "compiled"
    for q, v in states:
        a, b = reference.predict(q, v), compiled.predict(q, v)
        assert a.t.shape == b.t.shape
        np.testing.assert_array_equal(b.t, a.t)
        np.testing.assert_allclose(b.q, a.q, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.v, a.v, rtol=1e-9, atol=1e-12)
        assert b.stop_time == a.stop_time


@pytest.mark.parametrize("smoothing", ["none", "small_region", "oscillation_check"])
def test_compiled_equals_reference(drive_robot, smoothing, random_states):
    law = _law(drive_robot, "simultaneous", smoothing)
    _assert_same(dict(robot=drive_robot, law=law), random_states(drive_robot, 4))


def test_compiled_world_arm_with_latch_equals_reference(drive_robot, random_states):
    law = _law(drive_robot, "simultaneous", "oscillation_check")
    world = Dynamics(payload_plant(load_scenario("sphere_real"), 3.0))
    latch = HoldLatch(law=law, rest_velocity=0.01)
    options = dict(robot=drive_robot, law=law, world=world, latch=latch, substeps=2)
    _assert_same(options, random_states(drive_robot, 4, seed=1))


def test_uncovered_laws_run_in_python(drive_robot, drive_train):
    damping = np.ones(drive_robot.n)
    law = _law(drive_robot, "joint_damping", "none", damping=damping)
    predictor = ExactPredictor(robot=drive_robot, law=law, compiled=True)
    assert predictor.kernel_note == (
        "python: braking law 'joint_damping' runs in Python (compiled: simultaneous)"
    )
