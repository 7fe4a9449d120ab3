"""The diagram simulation scripts in diagrams/ run, and say what they claim."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from drake_brake.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"


def script(name: str):
    spec = importlib.util.spec_from_file_location(name, DIAGRAMS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def sphere():
    return load_scenario("sphere")


def test_run_diagram_brakes_short_of_the_sphere(sphere, capsys):
    result = script("run_diagram").run(sphere)
    assert result.summary["braked"] and not result.summary["collided"]
    assert f"{result.trigger_time}" in capsys.readouterr().out
    assert script("run_diagram").main(["sphere"]) == 0
    assert "scenario sphere: simultaneous braking" in capsys.readouterr().out


def test_own_system_logs_the_flange_speed(sphere):
    own = script("own_system")
    t, speed, fired = own.run(sphere)
    # Against the runner on the same scenario (the same closed loop), and finite differences
    # of the flange path from that run's FK.
    from drake_brake.runner import run

    result = run(sphere)
    assert fired is not None and fired == result.trigger_time
    ee = result.ee
    fd = np.linalg.norm(np.diff(ee, axis=0), axis=1) / np.diff(result.t)
    k = int(np.argmax(fd))
    assert speed.max() == pytest.approx(fd[k], rel=0.02)
    assert speed[-1] < 0.01  # at rest after braking


@pytest.mark.slow
def test_swap_predictor_runs_every_predictor_and_the_latency_one():
    # On the data-sheet arm: its 50 ms stops (against the drive train's 0.2 s) keep the exact
    # predictor's run, which integrates every stop, a few seconds long.
    data_sheet = "package://drake_brake_models/lwr4plus.urdf"
    sphere = load_scenario("sphere", override=f"robot: {{model: '{data_sheet}'}}")
    results = script("swap_predictor").run_all(sphere)
    assert list(results) == [
        "constant_inertia",
        "varying_inertia",
        "exact",
        "latency+varying_inertia",
    ]
    for r in results.values():
        assert r.summary["braked"] and not r.summary["collided"]
    # Braking one period later is foreseen: the latency predictor fires no later, and the arm
    # ends at least as far from the sphere.
    latency, plain = results["latency+varying_inertia"], results["varying_inertia"]
    assert latency.trigger_time <= plain.trigger_time
    assert latency.summary["final_distance_m"] >= plain.summary["final_distance_m"] - 1e-9
    assert all(math.isfinite(r.summary["final_distance_m"]) for r in results.values())
