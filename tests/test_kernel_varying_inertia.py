"""kernel/varying_inertia.py and kernel/bang_bang.py against their Python reference: the
varying-inertia prediction with compiled=True equals compiled=False (every compiled law,
smoothing and scheme, a payload range's world arms), and what falls back to Python says why."""

import numpy as np
import pytest

from drake_brake.braking import BrakingParams, make_law
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.kernel import cache_dir
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor
from drake_brake.robot import Robot, load_defaults
from drake_brake.scenario import load_scenario
from drake_brake.truth import payload_plant

N_STATES = 12
COMBINATIONS = [
    (law, smoothing, scheme)
    for law in ("simultaneous", "joint_damping")
    for smoothing in ("none", "small_region", "oscillation_check")
    for scheme in ("start", "midpoint")
]


def _law(robot, model, controller, smoothing, gain=1.0):
    params = BrakingParams(controller=controller, smoothing=smoothing, limit_scale=0.5)
    return make_law(
        params,
        effort_limit=robot.limits.effort,
        control_period=0.001,
        default_damping=gain * np.asarray(load_defaults(model).damping),
    )


def _assert_same(reference, compiled, states):
    for q, v in states:
        a, b = reference.predict(q, v), compiled.predict(q, v)
        assert a.t.shape == b.t.shape and a.breaks == b.breaks
        np.testing.assert_allclose(b.t, a.t, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.q, a.q, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(b.v, a.v, rtol=1e-9, atol=1e-12)
        assert b.stop_time == pytest.approx(a.stop_time, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("controller, smoothing, scheme", COMBINATIONS)
def test_compiled_equals_reference(
    drive_robot, drive_train, controller, smoothing, scheme, random_states
):
    law = _law(drive_robot, drive_train.model, controller, smoothing)
    make = lambda **kw: VaryingInertiaPredictor(robot=drive_robot, law=law, scheme=scheme, **kw)  # noqa: E731
    compiled = make(compiled=True)
    assert compiled.kernel_note == "compiled"
    _assert_same(make(), compiled, random_states(drive_robot, N_STATES))


@pytest.mark.parametrize("smoothing", ["none", "oscillation_check"])
def test_compiled_world_arm_equals_reference(drive_robot, drive_train, smoothing, random_states):
    """A payload range's ends: the law's torque from the model (no payload), the motion of an
    arm carrying 3 kg, the path ending at the hold's latch; also past MAX_INERTIA_RATIO (the
    model heavier than the world), where the step is taken period by period."""
    law = _law(drive_robot, drive_train.model, "simultaneous", smoothing)
    scenario = load_scenario("sphere_real")
    for mass in (3.0, 0.0):
        world = Dynamics(payload_plant(scenario, mass))
        model = Robot.load(model=drive_train.model) if mass else _heavy(scenario)
        latch = HoldLatch(law=law, rest_velocity=0.01)
        options = dict(robot=model, law=law, world=world, latch=latch, v_stop=0.01)
        compiled = VaryingInertiaPredictor(**options, compiled=True)
        assert compiled.kernel_note == "compiled"
        reference = VaryingInertiaPredictor(**options)
        _assert_same(reference, compiled, random_states(model, N_STATES, seed=int(mass)))


@pytest.mark.parametrize(
    "controller, smoothing", [("simultaneous", "oscillation_check"), ("joint_damping", "none")]
)
def test_compiled_equals_reference_where_joints_take_tau_max(
    drive_robot, drive_train, controller, smoothing, random_states
):
    """limit_scale 0.2 and a gravity margin: along these paths joints switch between the
    scaled limit and τ_max (BrakingLaw.torque_limit, kernel/limits.py joint_limit), on the
    model's arm and (simultaneous braking: joint damping's world arm runs in Python) on a 3 kg
    end's. The states do switch (checked), and the paths agree."""
    params = BrakingParams(controller=controller, smoothing=smoothing, limit_scale=0.2)
    law = make_law(
        params,
        effort_limit=drive_robot.limits.effort,
        control_period=0.001,
        default_damping=np.asarray(load_defaults(drive_train.model).damping),
        gravity_margin=0.05 * drive_robot.limits.effort,
    )
    states = random_states(drive_robot, N_STATES, seed=5)
    model = Dynamics(drive_robot.plant)
    switched = [np.any(law.torque_limit(model.terms(q, v)[2]) > law.tau_limit) for q, v in states]
    assert 0 < sum(switched) < len(states)
    world = Dynamics(payload_plant(load_scenario("sphere_real"), 3.0))
    latch = HoldLatch(law=law, rest_velocity=0.01)
    ends = [dict(world=world, latch=latch, v_stop=0.01)] if controller == "simultaneous" else []
    for options in [{}, *ends]:
        options = dict(robot=drive_robot, law=law, **options)
        compiled = VaryingInertiaPredictor(**options, compiled=True)
        assert compiled.kernel_note == "compiled"
        _assert_same(VaryingInertiaPredictor(**options), compiled, states)


def _heavy(scenario):
    """The drive arm with 20 kg at the flange, as a Robot (a model 2+ times the world's inertia
    in some direction: VaryingInertiaPredictor._period_steps)."""
    plant = payload_plant(scenario, 20.0)
    model = "package://drake_brake_models/lwr4plus_drive.urdf"
    instance = plant.GetModelInstanceByName("lwr4plus_drive")
    return Robot(plant, instance, defaults=load_defaults(model))


def test_diverging_hold_raises_the_reference_error(drive_robot, drive_train):
    """Gains 60× the default: held per period the damping diverges (dt·λ_max(M⁻¹K_d) ≥ 2);
    the fused loop reports it and the reference's own error is raised."""
    law = _law(drive_robot, drive_train.model, "joint_damping", "none", gain=60.0)
    q, v = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]), 0.01 * drive_robot.limits.velocity
    errors = []
    for compiled in (False, True):
        predictor = VaryingInertiaPredictor(robot=drive_robot, law=law, compiled=compiled)
        assert predictor.kernel_note == ("compiled" if compiled else "python")
        with pytest.raises(DrakeBrakeError, match="diverges here") as e:
            predictor.predict(q, v)
        errors.append(str(e.value))
    assert errors[0] == errors[1]


def test_uncovered_laws_run_in_python_and_say_why(drive_robot, drive_train, random_states):
    law = _law(drive_robot, drive_train.model, "hypercube", "none")
    predictor = VaryingInertiaPredictor(robot=drive_robot, law=law, compiled=True)
    assert predictor.kernel_note == (
        "python: braking law 'hypercube' runs in Python (compiled: simultaneous, joint_damping)"
    )
    q, v = random_states(drive_robot, 1)[0]
    reference = VaryingInertiaPredictor(robot=drive_robot, law=law).predict(q, v)
    np.testing.assert_array_equal(predictor.predict(q, v).q, reference.q)
    python = VaryingInertiaPredictor(robot=drive_robot, law=law)
    assert python.kernel_note == "python"


def test_cache_dir_follows_the_kernel_sources(tmp_path, monkeypatch):
    """numba checks only a function's own file; the cache directory is keyed by every kernel
    file, so an edit to one (chain.py, inlined elsewhere) leaves no stale code."""
    import drake_brake.kernel as kernel

    for path in kernel._HERE.glob("*.py"):
        (tmp_path / path.name).write_bytes(path.read_bytes())
    monkeypatch.setattr(kernel, "_HERE", tmp_path)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    before = cache_dir()
    assert before.parent == tmp_path / "cache" / "drake_brake" / "numba"
    (tmp_path / "chain.py").write_text((tmp_path / "chain.py").read_text() + "\n# edited\n")
    assert cache_dir() != before


def test_the_inertia_ratio_proof_agrees_with_the_ratio(drive_robot, random_states):
    """bang_bang.below_ratio (a Cholesky factor of (2 − margin) M_w − M) says True only where
    largest_generalized_eigenvalue is below 2, and says it wherever the ratio is clearly below:
    random pairs with ratios around 2, and the drive arm against itself with 0 and 3 kg."""
    from drake_brake.kernel import bang_bang

    rng = np.random.default_rng(0)
    pairs = []
    for _ in range(3000):
        B = rng.standard_normal((7, 7))
        B = B @ B.T + rng.choice([1e-3, 1.0]) * np.eye(7)
        scale = rng.uniform(1.0, 3.0)
        L = np.linalg.cholesky(B)
        A = L @ np.diag(rng.uniform(0.0, 1.0, 7) * scale) @ L.T  # λ_max(B⁻¹A) ≤ scale
        pairs.append((0.5 * (A + A.T), B))
    scenario = load_scenario("sphere_real")
    arms = [Dynamics(payload_plant(scenario, mass)) for mass in (0.0, 3.0)]
    model = Dynamics(drive_robot.plant)
    for q, v in random_states(drive_robot, 20):
        M = model.terms(q, v)[0]
        for arm in arms:
            pairs += [(M, arm.terms(q, v)[0]), (arm.terms(q, v)[0], M)]
    proved = 0
    for A, B in pairs:
        rho = bang_bang.largest_generalized_eigenvalue(A, B)
        if bang_bang.below_ratio(A, B, 2.0):
            assert rho < 2.0
            proved += 1
        else:
            assert rho > 2.0 * (1.0 - 1e-5)
    assert proved > len(pairs) // 4
