"""detection/bounds.py: the declared ranges' corners bound the model's error in the residual."""

import numpy as np
import pytest

from drake_brake.detection import bounds
from drake_brake.dynamics import Dynamics
from drake_brake.model import payload_range_plants
from drake_brake.scenario import load_scenario
from drake_brake.truth import payload_plant

RANGE = "{known: {payload_mass: [0.0, 3.0], mass_scale: [0.9, 1.1]}}"


@pytest.fixture(scope="module")
def arms():
    scenario = load_scenario("sphere", override=RANGE)
    model = Dynamics(payload_plant(scenario, 1.5, 1.0))  # the midpoints, as the layer's model
    corners = [Dynamics(p) for p in payload_range_plants(scenario)]
    inside = [Dynamics(payload_plant(scenario, m, k)) for m, k in ((0.4, 0.95), (2.9, 1.08))]
    return model, corners, inside


def test_an_arm_inside_the_ranges_errs_no_more_than_the_corners(arms):
    model, corners, inside = arms
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(40):
        q, v = rng.uniform(-1.5, 1.5, 7), rng.uniform(-1.5, 1.5, 7)
        tau = rng.uniform(-40.0, 40.0, 7)
        M, Cv, g = model.terms(q, v)
        bound = bounds.model_error((M, Cv, g), corners, q, v, tau)
        for truth in inside:
            Mt, Cvt, gt = truth.terms(q, v)
            e = M @ np.linalg.solve(Mt, tau - Cvt - gt) + Cv + g - tau
            assert np.all(np.abs(e) <= bound + 1e-9)
            worst = max(worst, float(np.max(np.abs(e))))
    assert worst > 0.5  # the error the bound covers is not nothing: N·m
    assert not np.any(
        bounds.model_error(model.terms(q, v), [], q, v, tau)
    )  # nothing declared, no error


def test_friction_and_noise_bounds():
    np.testing.assert_allclose(
        bounds.friction(np.array([-2.0, 0.0]), np.array([0.5, 0.5]), np.array([1.0, 3.0])),
        [2.0, 3.0],
    )
    M = np.array([[2.0, -1.0], [-1.0, 3.0]])
    np.testing.assert_allclose(bounds.noise(M, np.array([10.0, 20.0]), 0.01), [1.2, 3.2])
