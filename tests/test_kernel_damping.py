"""kernel/damping.py against its Python reference: the constant- and varying-inertia predictors'
joint-damping predictions with compiled=True equal those with compiled=False."""

import numpy as np
import pytest

from drake_brake.braking import BrakingParams, make_law
from drake_brake.braking.joint_damping import saturates
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.kernel import damping as kernel
from drake_brake.prediction.constant_inertia import ConstantInertiaPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor
from drake_brake.robot import load_defaults

N_STATES = 40
SMOOTHINGS = ("none", "small_region", "oscillation_check")
PREDICTORS = {
    "constant_inertia": (ConstantInertiaPredictor, {}),
    "varying_inertia/start": (VaryingInertiaPredictor, {"scheme": "start"}),
    "varying_inertia/midpoint": (VaryingInertiaPredictor, {"scheme": "midpoint"}),
}


def _law(robot, model, smoothing, gain=1.0):
    """joint_damping at 1 kHz with the drive arm's default gains times `gain`."""
    damping = gain * np.asarray(load_defaults(model).damping)
    params = BrakingParams(
        controller="joint_damping", smoothing=smoothing, damping=damping.tolist()
    )
    return make_law(params, effort_limit=robot.limits.effort, control_period=0.001)


@pytest.fixture(scope="module")
def states(drive_robot):
    """(q, v) within the limits: q over 90 % of the range, v up to the velocity limits, about
    half of them scaled down so that −K_d q̇ starts inside the torque box."""
    lim = drive_robot.limits
    mid = 0.5 * (lim.position_upper + lim.position_lower)
    half = lim.position_upper - mid
    rng = np.random.default_rng(7)
    out = []
    for k in range(N_STATES):
        q = mid + 0.9 * half * rng.uniform(-1.0, 1.0, len(mid))
        v = lim.velocity * rng.uniform(-1.0, 1.0, len(mid)) * (1.0 if k % 2 else 0.05)
        out.append((q, v))
    return out


def _assert_same(a, b):
    assert len(a.t) == len(b.t)
    np.testing.assert_allclose(b.t, a.t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.q, a.q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.v, a.v, rtol=1e-9, atol=1e-12)
    assert b.stop_time == pytest.approx(a.stop_time, rel=1e-9, abs=1e-12)  # inf == inf too


def test_states_cover_both_phases(drive_robot, drive_train, states):
    """The states exercise the saturated phase and the pure closed form alike."""
    law = _law(drive_robot, drive_train.model, "none")
    dynamics = Dynamics(drive_robot.plant)
    sat = [saturates(v, law.damping, *law.box(*dynamics.terms(q, v)[1:])) for q, v in states]
    assert 5 <= sum(sat) <= N_STATES - 5


# Gains 20× the default too: dt·λ_max(M⁻¹K_d) near 1 (still < 2), where the oscillation check
# locks modes and DampingMotion restarts its closed form (with the default gains it rarely
# fires), and where −K_d q̇ saturates even at the slow states, below small_region_velocity (with
# the default gains the small-region fade never acts within the saturated phase).
@pytest.mark.parametrize("predictor", PREDICTORS)
@pytest.mark.parametrize("smoothing, gain", [(s, g) for s in SMOOTHINGS for g in (1.0, 20.0)])
def test_compiled_equals_reference(drive_robot, drive_train, states, predictor, smoothing, gain):
    law = _law(drive_robot, drive_train.model, smoothing, gain)
    cls, options = PREDICTORS[predictor]
    reference = cls(robot=drive_robot, law=law, **options)
    compiled = cls(robot=drive_robot, law=law, compiled=True, **options)
    finite = 0
    for q, v in states:
        a, b = reference.predict(q, v), compiled.predict(q, v)
        _assert_same(a, b)
        finite += bool(np.isfinite(a.stop_time))
    assert finite > 0


def test_oscillation_check_locks_modes(drive_robot, drive_train, states):
    """The gain-20 case above does reach the lock variant: some motion has several segments."""
    from drake_brake.prediction.closed_forms import DampingMotion

    law = _law(drive_robot, drive_train.model, "oscillation_check", 20.0)
    dynamics = Dynamics(drive_robot.plant)
    counts = []
    for q, v in states:
        M = dynamics.terms(q, v)[0]
        motion = DampingMotion(M, law.damping, law.control_period, lock=True)
        counts.append(len(motion.solve(v, 2.0, 1e-3).segments))
    assert max(counts) > 1


@pytest.mark.parametrize("predictor", PREDICTORS)
def test_diverging_hold_raises_the_reference_error(drive_robot, drive_train, predictor):
    """Gains 60× the default: dt·λ_max(M⁻¹K_d) ≥ 2 (≤ 0.054 with the defaults), held per period
    the damping diverges, and without the oscillation check both paths refuse alike."""
    law = _law(drive_robot, drive_train.model, "none", 60.0)
    cls, options = PREDICTORS[predictor]
    q, v = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]), 0.01 * drive_robot.limits.velocity
    messages = []
    for compiled in (False, True):
        with pytest.raises(DrakeBrakeError, match="diverges here") as error:
            cls(robot=drive_robot, law=law, compiled=compiled, **options).predict(q, v)
        messages.append(str(error.value))
    assert messages[0] == messages[1]


def test_smoothing_codes(drive_robot, drive_train):
    codes = {s: kernel.smoothing_code(_law(drive_robot, drive_train.model, s)) for s in SMOOTHINGS}
    assert codes == {
        "none": kernel.SMOOTHING_NONE,
        "small_region": kernel.SMOOTHING_SMALL_REGION,
        "oscillation_check": kernel.SMOOTHING_OSCILLATION_CHECK,
    }
    assert len(set(codes.values())) == 3


@pytest.mark.parametrize("predictor", PREDICTORS)
def test_compiled_equals_reference_cut_by_max_time(drive_robot, drive_train, states, predictor):
    """max_time 0.03 s: most predictions end still moving (stop_time inf), some inside the
    saturated phase (gains 20×), where the closed form reaches t_end."""
    cls, options = PREDICTORS[predictor]
    moving = 0
    for gain in (1.0, 20.0):
        law = _law(drive_robot, drive_train.model, "oscillation_check", gain)
        reference = cls(robot=drive_robot, law=law, max_time=0.03, **options)
        compiled = cls(robot=drive_robot, law=law, max_time=0.03, compiled=True, **options)
        for q, v in states:
            a, b = reference.predict(q, v), compiled.predict(q, v)
            _assert_same(a, b)
            moving += a.stop_time == np.inf
    assert moving > 0


def test_the_event_scan_skips_only_points_that_cannot_be_at_rest():
    """kernel._events without the oscillation check computes the speed only where rest is
    possible: the same first index at rest, and the same speeds around it (what _crossing
    reads), as the scan of every grid point, over random decays, horizons and v_stop — with
    the slow modes' rest near the grid's points, where a skip too far would show."""
    rng = np.random.default_rng(0)
    grid, hits = kernel.GRID, 0
    for _ in range(2000):
        n, nf = 7, int(rng.integers(1, 8))
        phi = rng.standard_normal((n, nf))
        lam = np.sort(rng.uniform(0.0, 200.0, nf) * rng.choice([1e-3, 1.0], nf))
        z0 = rng.standard_normal(nf) * rng.choice([1e-3, 1.0, 10.0])
        horizon = rng.uniform(0.0, 0.05) * rng.choice([1.0, 10.0])
        zt = np.empty(nf)
        tau = kernel._linspace(0.0, horizon, grid)
        every = np.array([kernel._speed_at(t, phi, lam, z0, zt)[0] for t in tau])
        # v_stop at or just past a grid point's speed: rest exactly there or just after it.
        v_stop = every[int(rng.integers(grid))] * (1.0 + rng.choice([0.0, 1e-12, -1e-12]))
        free = np.ones(nf, dtype=bool)
        empty = np.zeros((nf, nf))
        _, speed, stop_k, lock_k = kernel._events(
            phi, lam, z0, empty, np.ones(nf), free, np.ones(nf), empty, 1e-3, False, horizon,
            v_stop, grid,
        )  # fmt: skip
        at_rest = np.flatnonzero(every <= v_stop)
        assert stop_k == (at_rest[0] if at_rest.size else grid) and lock_k == grid
        if stop_k < grid:
            hits += 1
            assert speed[stop_k] == every[stop_k]
            assert stop_k == 0 or speed[stop_k - 1] == every[stop_k - 1]
    assert hits > 1000
