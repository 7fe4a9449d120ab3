"""Campaign scenarios: reproducible from the seed alone, within the limits, on the path."""

import dataclasses

import numpy as np
import pytest

from drake_brake.campaign.generate import (
    BASE,
    MISS,
    START,
    GeneratorParams,
    generate,
    reject_reason,
)
from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model
from drake_brake.motion import minimum_jerk_trajectory, peak_velocity
from drake_brake.scenario import load_scenario
from drake_brake.scene import Plane, Sphere

PARAMS = GeneratorParams(seed=7)


@pytest.fixture(scope="module")
def template():
    return load_scenario()


@pytest.fixture(scope="module")
def scenarios(template):
    return {i: generate(template, i, PARAMS) for i in range(4)}


def test_the_same_seed_gives_the_same_scenarios_in_any_order(template, scenarios):
    # Another order, and an index alone (as one worker of many would draw it).
    again = {i: generate(template, i, PARAMS) for i in (3, 1, 0, 2)}
    assert all(again[i] == scenarios[i] for i in scenarios)
    assert generate(template, 2, GeneratorParams(seed=7)).text == scenarios[2].text
    assert all(g.text is not None for g in scenarios.values())
    assert len({g.text for g in scenarios.values()}) == len(scenarios)  # indices differ


def test_another_seed_gives_other_scenarios(template, scenarios):
    other = generate(template, 0, GeneratorParams(seed=8))
    assert other.text is not None and other.text != scenarios[0].text


def _scenario(g):
    return load_scenario(text=g.text)


def test_motions_stay_within_the_limits_and_the_speed_fraction(template):
    limits = make_model(template).robot.limits
    for fraction in (0.9, 0.4):
        params = GeneratorParams(seed=3, speed_fraction=fraction)
        for i in range(3):
            m = _scenario(generate(template, i, params)).motion
            points = np.array([m.initial, *m.waypoints])
            assert np.all(points >= limits.position_lower + params.limit_margin - 1e-6)
            assert np.all(points <= limits.position_upper - params.limit_margin + 1e-6)
            trajectory = minimum_jerk_trajectory(
                initial=m.initial, waypoints=m.waypoints, durations=m.durations
            )
            ratio = peak_velocity(trajectory) / limits.velocity
            assert ratio.max() <= fraction + 1e-9
            # The durations come from the limits: the fastest joint reaches at least half of
            # the fraction (unless the shortest segment bound made it slower).
            assert ratio.max() >= 0.5 * fraction - 0.01 or min(m.durations) == params.min_duration


def test_kept_scenarios_start_clear_and_their_reference_path_collides(template, scenarios):
    for g in scenarios.values():
        s = _scenario(g)
        assert s.scene.obstacles and s.braking == template.braking
        assert s.predictor == template.predictor and s.robot == template.robot
        assert reject_reason(s, PARAMS) is None
        clearance = make_model(s).clearance
        assert clearance.distance(s.motion.initial) > s.threshold + PARAMS.start_margin
        assert sum(g.dropped.values()) == g.drawn - 1


def test_candidates_off_the_path_at_the_start_or_at_the_base_are_rejected(scenarios):
    s = _scenario(scenarios[0])

    def with_obstacle(obstacle):
        return dataclasses.replace(s, scene=dataclasses.replace(s.scene, obstacles=[obstacle]))

    far = Sphere(name="far", center=[5.0, 5.0, 5.0], radius=0.1)
    assert reject_reason(with_obstacle(far), PARAMS) == MISS
    flange = make_model(s).robot.ee_position(np.asarray(s.motion.initial))
    at_start = Sphere(name="start", center=list(flange), radius=0.05)
    assert reject_reason(with_obstacle(at_start), PARAMS) == START
    floor = Plane(name="floor", point=[0.0, 0.0, 0.05])
    assert reject_reason(with_obstacle(floor), PARAMS) == BASE


def test_bad_generator_parameters_are_refused():
    with pytest.raises(DrakeBrakeError, match=r"speed_fraction must be in \(0, 1\]"):
        GeneratorParams(speed_fraction=1.5).validate()
    with pytest.raises(DrakeBrakeError, match="seed must be an integer ≥ 0"):
        GeneratorParams(seed=-1).validate()
