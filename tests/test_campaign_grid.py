"""The campaign's grid: each combination is an override that loads on a scenario and sets what
its name says; the progress bar's line."""

import io

import pytest

from drake_brake.campaign.grid import IMPERFECTIONS, Combination, make_grid, parse_controller
from drake_brake.campaign.progress import ProgressBar
from drake_brake.errors import DrakeBrakeError
from drake_brake.scenario import load_scenario


def test_every_imperfection_loads_and_sets_its_fields():
    loaded = {
        name: load_scenario(
            override=Combination(
                controller="hypercube", smoothing="none", predictor="exact", imperfection=name
            ).override()
        )
        for name in IMPERFECTIONS
    }
    for s in loaded.values():
        assert (s.braking.controller, s.braking.smoothing) == ("hypercube", "none")
        assert s.predictor.name == "exact" and s.braking_enabled
        assert s.braking.limit_scale == 0.5  # the rest of braking is the scenario's
    assert loaded["perfect"].latency_ticks() == 0 and loaded["perfect"].truth.payload.mass == 0
    assert (loaded["latency"].sensing.latency_ticks, loaded["latency"].actuation.latency_ticks) == (
        1,
        1,
    )
    assert loaded["noise"].sensing.position_noise == 5e-4 and loaded["noise"].sensing.filtered()
    assert loaded["payload"].truth.payload.mass == 2.0
    assert loaded["payload"].known.payload_mass == [0.0, 3.0]
    assert loaded["friction"].truth.friction.coulomb[0] == 5
    assert loaded["mass"].truth.mass_scale == 1.1 and loaded["mass"].known.mass_scale == [0.9, 1.1]
    unguarded = load_scenario(override=Combination(guarded=False).override())
    assert not unguarded.braking_enabled


def test_the_grid_is_the_product_in_order():
    grid = make_grid(
        controllers=[("simultaneous", "oscillation_check"), ("joint_damping", "none")],
        predictors=["varying_inertia", "constant_inertia"],
        imperfections=["perfect", "noise"],
    )
    assert len(grid) == 8 and len({c.label for c in grid}) == 8
    assert grid[0].label == "simultaneous/oscillation_check × varying_inertia × perfect"
    assert grid[-1].label == "joint_damping/none × constant_inertia × noise"
    assert parse_controller("hypercube", "small_region") == ("hypercube", "small_region")
    with pytest.raises(DrakeBrakeError, match="--controllers: a controller is given twice"):
        make_grid(
            controllers=[("hypercube", "none")] * 2, predictors=["exact"], imperfections=["perfect"]
        )


def test_the_progress_bar_counts_and_estimates():
    stream = io.StringIO()
    bar = ProgressBar(stream=stream, every=0.0)
    bar.update(done=5, total=10, resumed=5, collisions=1, errors=0)
    line = stream.getvalue()
    assert "[###############...............] 5/10 runs (5 resumed), 1 collisions, 0 errors" in line
    assert "ETA ?" in line  # nothing run by this invocation yet: no rate
    bar.update(done=6, total=10, resumed=5, collisions=1, errors=2)
    last = stream.getvalue().splitlines()[-1]
    assert "6/10 runs" in last and "2 errors" in last and "ETA ?" not in last
