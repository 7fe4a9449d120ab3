"""The shipped scenarios of the iiwa14 and the Panda (diagrams/iiwa14_sphere.yaml,
panda_sphere.yaml): each loads by name on its own arm; unguarded, its motion runs into the sphere;
guarded (simultaneous braking, varying-inertia prediction), it stops about ε short of it."""

import pytest

from drake_brake.runner import run
from drake_brake.scenario import load_scenario

ARM_SCENARIOS = {
    "iiwa14_sphere": "package://drake_brake_models/iiwa14_drive.urdf",
    "panda_sphere": "package://drake_brake_models/panda_drive.urdf",
}


@pytest.mark.parametrize("name", sorted(ARM_SCENARIOS))
def test_loads_by_name_on_its_arm(name):
    scenario = load_scenario(name)
    assert scenario.name == name
    assert scenario.robot.model == ARM_SCENARIOS[name]
    assert (scenario.braking.controller, scenario.predictor.name) == (
        "simultaneous",
        "varying_inertia",
    )


@pytest.mark.parametrize("name", sorted(ARM_SCENARIOS))
def test_unguarded_the_motion_hits_the_sphere(name):
    s = run(load_scenario(name, override="braking_enabled: false")).summary
    assert not s["braked"] and s["collided"]
    assert s["min_distance_m"] < -0.05  # through it, not grazing


@pytest.mark.parametrize("name", sorted(ARM_SCENARIOS))
def test_guarded_it_stops_about_epsilon_short(name):
    s = run(load_scenario(name)).summary
    eps = s["threshold_m"]
    assert s["braked"] and not s["collided"]
    assert s["stop_time_s"] > s["trigger_time_s"] > 0
    # ε less the prediction's error on this motion and one tick's approach.
    assert s["min_distance_m"] >= eps - 0.005
    assert s["final_distance_m"] <= eps + 0.01
