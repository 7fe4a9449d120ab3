"""The fast d̂ (distance/bound.py) against its definition (distance/reference.py).

The contract: wherever the reference bound is ≤ `above` the fast one equals it; elsewhere the
fast one is a lower bound > `above`; NaN where the reference is NaN. So both give the same
decision. Checked on random braking paths against fixed and moving obstacles (both modes),
ticks in sequences that hand their anchors on as the trigger's do, compiled and not; on every
tick of every shipped scenario (the trigger's audit); and each check is shown to fail when one
part of the fast path is broken on purpose.
"""

import math
from dataclasses import dataclass

import numpy as np
import pytest

from drake_brake.distance import DistanceBound, reference_bound
from drake_brake.distance import walk as walk_module
from drake_brake.layer.parts import row_timing
from drake_brake.model import make_model
from drake_brake.runner import run
from drake_brake.safety.audit import TOLERANCE
from drake_brake.scenario import load_scenario

SCENES = {
    "sphere": ("sphere", ""),
    # cylinders against a box and a half-space: the pairs coal measures
    "box_plane": (
        "sphere",
        "scene: {obstacles: [!Box {name: box, center: [-0.45, 0.1, 0.55], size: [0.2, 0.3, 0.25]},"
        " !Plane {name: floor, point: [0, 0, 0.0], normal: [0, 0, 1], extent: 2.0}]}",
    ),
    "person_bounded": ("coffee", ""),
    "person_known": ("coffee", "scene: {moving_mode: known}"),
}


@dataclass
class Tick:
    Q: np.ndarray
    V: np.ndarray
    t: np.ndarray
    breaks: tuple
    now: float
    offset: float  # m: `above` is the reference's bound plus this
    ref: float = math.nan  # m: reference_bound of the tick


def _path(rng, q0, v0, rows: int, stop: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A braking-like path: q̇ falls linearly from v0 to 0 over `stop` s (rows unevenly spaced)."""
    t = np.sort(np.concatenate([[0.0, stop], rng.uniform(0.0, stop, rows - 2)]))
    V = v0 * (1.0 - t / stop)[:, None]
    Q = q0 + v0 * (t - 0.5 * t**2 / stop)[:, None]
    return t, Q, V


def _ticks(rng, model, sequences: int, per_sequence: int) -> list[list[Tick]]:
    """Sequences of ticks: each tick's start one control period of motion on from the last (as
    consecutive ticks of a run), its path through the scene's obstacles."""
    scenario = model["scenario"]
    lo, hi = model["limits"]
    out = []
    for _ in range(sequences):
        q = np.array(scenario.motion.initial) + rng.normal(0.0, 0.3, len(lo))
        q = np.clip(q, lo + 0.4, hi - 0.4)
        v = rng.uniform(-1.5, 1.5, len(lo))
        now = float(rng.uniform(0.0, 1.5))
        ticks = []
        for _ in range(per_sequence):
            q, now = q + v * 0.004, now + 0.004
            paths = [_path(rng, q, v * s, int(rng.integers(3, 14)), float(rng.uniform(0.1, 0.3)))
                     for s in ([1.0] if rng.random() < 0.6 else [1.0, 0.8, 1.2])]  # fmt: skip
            breaks = tuple(np.cumsum([len(p[0]) for p in paths])[:-1].tolist())
            t, Q, V = (np.concatenate([p[i] for p in paths]) for i in range(3))
            ticks.append(Tick(Q, V, t, breaks, now, float(rng.uniform(-0.15, 0.15))))
        out.append(ticks)
    return out


def violations(bound: DistanceBound, sequences: list[list[Tick]], exact: bool = False) -> list:
    """The ticks where the fast bound breaks its contract with the reference (tick.ref)."""
    found = []
    for ticks in sequences:
        anchors = bound.empty_anchors() if bound.keeps_anchors else None
        for k, tick in enumerate(ticks):
            ref = tick.ref
            above = math.inf if exact else ref + tick.offset
            result = bound(tick.Q, tick.V, tick.t, tick.breaks, now=tick.now, above=above,
                           anchors=anchors)  # fmt: skip
            anchors, fast = result.anchors, result.value
            if math.isnan(ref):
                ok = math.isnan(fast)
            elif ref <= above:
                ok = abs(fast - ref) <= TOLERANCE
            else:
                ok = above < fast <= ref + TOLERANCE
            if not ok:
                found.append((k, ref, fast, above))
    return found


@pytest.fixture(scope="module")
def models():
    out = {}
    for name, (base, text) in SCENES.items():
        scenario = load_scenario(base, override=text)
        model = make_model(scenario)
        robot = model.robot
        out[name] = {
            "scenario": scenario,
            "model": model,
            "limits": (robot.limits.position_lower, robot.limits.position_upper),
        }
    return out


def _bound(entry, compiled: bool = True) -> DistanceBound:
    scenario, model = entry["scenario"], entry["model"]
    timing = row_timing(scenario, model.clearance, model.moving)
    return DistanceBound(clearance=model.clearance, timing=timing, compiled=compiled)


@pytest.fixture(scope="module")
def paths(models):
    """Per scene, sequences of ticks with their reference bound computed once."""
    rng = np.random.default_rng(22)
    out = {}
    for name, entry in models.items():
        bound = _bound(entry)
        out[name] = _ticks(rng, entry, 5, 12)
        for tick in (tick for ticks in out[name] for tick in ticks):
            tick.ref = reference_bound(bound.clearance, bound.timing, tick.Q, tick.V, tick.t,
                                       tick.breaks, now=tick.now)  # fmt: skip
    return out


def test_there_are_enough_random_paths_on_both_sides_of_above(paths):
    ticks = [tick for sequences in paths.values() for s in sequences for tick in s]
    assert len(ticks) >= 200
    assert all(math.isfinite(tick.ref) for tick in ticks)
    near = [tick.ref < 0.3 for tick in ticks]  # paths that come near the obstacles, not only far
    assert 0.2 < np.mean(near)
    assert {tick.offset >= 0 for tick in ticks} == {True, False}


@pytest.mark.parametrize("scene", list(SCENES))
@pytest.mark.parametrize("compiled", [True, False])
def test_the_fast_bound_keeps_its_contract_on_random_paths(models, paths, scene, compiled):
    assert violations(_bound(models[scene], compiled), paths[scene]) == []


@pytest.mark.parametrize("scene", ["sphere", "person_known"])
def test_with_above_infinite_the_fast_bound_is_the_reference(models, paths, scene):
    assert violations(_bound(models[scene]), paths[scene][:2], exact=True) == []


def test_a_path_not_finite_is_nan_in_both(models):
    bound = _bound(models["sphere"])
    Q = np.zeros((3, 7))
    Q[1, 2] = math.nan
    V, t = np.zeros((3, 7)), np.array([0.0, 0.1, 0.2])
    ref = reference_bound(bound.clearance, bound.timing, Q, V, t, now=0.0)
    fast = bound(Q, V, t, now=0.0, above=0.05, anchors=bound.empty_anchors())
    assert math.isnan(ref) and math.isnan(fast.value)


# --- broken on purpose: each check above must fail --------------------------------------------


def _loosened_scan(L, P, D, above):
    """sparse_scan, but a row the travel keeps above `above` - 0.1 counts as cleared."""
    return walk_module._sparse_scan(L, P, D, above - 0.1)


def _break(bound: DistanceBound, monkeypatch, part: str) -> None:
    clearance = bound.clearance
    if part == "travel":  # the motion between rows under-estimated
        travel = bound._travel
        monkeypatch.setattr(
            bound, "_travel", lambda *a: (lambda r: (0.5 * r[0], *r[1:]))(travel(*a))
        )
    elif part == "pair_bounds":  # the pairs' bounds without the shapes' radii: too high
        poses = clearance._poses
        bounds = poses._bounds

        def without_radii(X, ia, ib, axes, offset, out):
            axes = axes.copy()
            axes[:, [1, 3]] = 0.0
            return bounds(X, ia, ib, axes, offset, out)

        monkeypatch.setattr(poses, "_bounds", without_radii)
    elif part == "walk":  # rows skipped that the travel does not clear
        monkeypatch.setattr(walk_module, "sparse_scan", _loosened_scan)
    elif part == "anchors":  # earlier ticks' measurements trusted too far
        anchor_bounds = bound._bounds
        monkeypatch.setattr(bound, "_bounds", lambda *a: anchor_bounds(*a) + 0.1)
    elif part == "growth":  # a moving obstacle's reach left out
        timing = bound.timing
        monkeypatch.setattr(bound, "timing", type(timing)(
            mode=timing.mode, latency=timing.latency,
            reaction_time=timing.reaction_time))  # fmt: skip
        monkeypatch.setattr(bound, "measure", lambda q, now, t_i: clearance.distance(q, time=now))
    else:
        raise ValueError(part)


@pytest.mark.parametrize(
    ("scene", "part"),
    [
        ("sphere", "travel"),
        ("sphere", "pair_bounds"),
        ("person_bounded", "pair_bounds"),
        ("sphere", "walk"),
        ("box_plane", "anchors"),
        ("person_bounded", "growth"),
    ],
)
def test_each_check_fails_when_the_fast_path_is_broken(models, paths, scene, part, monkeypatch):
    bound = _bound(models[scene])
    assert violations(bound, paths[scene]) == []
    _break(bound, monkeypatch, part)
    assert violations(bound, paths[scene]) != []


# --- every tick of every shipped scenario ------------------------------------------------------

SHIPPED = ["sphere", "sphere_constant", "sphere_fast", "plane", "coffee", "sphere_real"]


def _audited(name: str, extra: str = ""):
    # The deadline off: a tick's decision then does not depend on the machine's speed.
    text = "predictor: {audit: true, deadline: false}\n" + extra
    return run(load_scenario(name, override=text)).summary


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_every_tick_of_a_shipped_scenario_decides_as_the_reference(name):
    summary = _audited(name)
    audit = summary["audit"]
    assert summary["braked"]
    assert audit["ticks"] >= 0.9 * summary["trigger_time_s"] / 0.001
    assert (audit["decisions_differ"], audit["values_differ"]) == (0, 0), audit["first"]


def test_the_audit_fails_when_the_fast_path_is_broken(monkeypatch):
    monkeypatch.setattr(walk_module, "sparse_scan", _loosened_scan)
    audit = _audited("sphere", "duration: 0.6")["audit"]
    assert audit["values_differ"] > 0
