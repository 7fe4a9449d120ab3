"""The braking simulation: every controller stops the arm within the torque limits."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drake_brake.braking import BrakingParams
from drake_brake.braking_simulator import BrakingSimulator, simulate_braking
from drake_brake.errors import DrakeBrakeError
from drake_brake.metrics import chattering

STATE_INDICES = range(4)  # conftest's braking_states: the nominal pose and 3 random ones

SMOOTH_LAWS = [
    ("joint_damping", "oscillation_check"),  # the default smoothing, stable at 1 kHz
    ("hypercube", "oscillation_check"),
    ("simultaneous", "oscillation_check"),
    ("simultaneous", "small_region"),
]
PLAIN = ("simultaneous", "none")
LIMIT_SLACK = 1e-9  # relative: rounding only


class Runs:
    """One BrakingSimulator per law, built on first use; each run's log is kept for later tests."""

    def __init__(self, states):
        self.states = states
        self._simulators = {}
        self._logs = {}

    def simulator(self, law) -> BrakingSimulator:
        if law not in self._simulators:
            controller, smoothing = law
            params = BrakingParams(controller=controller, smoothing=smoothing)
            self._simulators[law] = BrakingSimulator(params)
        return self._simulators[law]

    def log(self, law, index):
        if (law, index) not in self._logs:
            self._logs[law, index] = self.simulator(law).run(*self.states[index])
        return self._logs[law, index]


@pytest.fixture(scope="module")
def runs(braking_states):
    assert len(braking_states) == len(STATE_INDICES)
    return Runs(braking_states)


def _ids(laws):
    return ["-".join(law) for law in laws]


def test_states_start_at_maximum_velocity(robot, braking_states):
    for q0, v0 in braking_states:
        robot.check_state(q0, v0)
        np.testing.assert_allclose(np.abs(v0), robot.limits.velocity, rtol=1e-9)
    # Not all the same sign pattern.
    assert len({tuple(np.sign(v0)) for _, v0 in braking_states}) == len(braking_states)


@pytest.mark.parametrize("index", STATE_INDICES)
@pytest.mark.parametrize("law", SMOOTH_LAWS, ids=_ids(SMOOTH_LAWS))
def test_brakes_to_rest(runs, law, index):
    log = runs.log(law, index)
    simulator = runs.simulator(law)
    assert log.stopped, f"not at rest after {simulator.max_time} s"
    # At rest from the stop on, through the settle time.
    assert np.all(np.abs(log.v[log.stop_index :]) <= simulator.rest_velocity)
    assert log.t[-1] == pytest.approx(log.stop_time + simulator.settle)
    # Before it, some joint was still moving: stop_index is the first tick at rest.
    assert np.max(np.abs(log.v[log.stop_index - 1])) > simulator.rest_velocity


@pytest.mark.parametrize("index", STATE_INDICES)
@pytest.mark.parametrize("law", [*SMOOTH_LAWS, PLAIN], ids=_ids([*SMOOTH_LAWS, PLAIN]))
def test_never_exceeds_the_torque_limits(runs, dynamics, law, index):
    log = runs.log(law, index)
    brake = runs.simulator(law).controller.law
    limit = brake.params.limit_scale * runs.simulator(law).robot.limits.effort
    np.testing.assert_array_equal(brake.tau_limit, limit)
    assert np.all(np.abs(log.tau) <= limit * (1 + LIMIT_SLACK))
    # Every logged torque is the law's ũ + C q̇ + g at that tick: what predictors integrate.
    for q, v, tau in zip(log.q[:-1], log.v[:-1], log.tau[:-1], strict=True):
        M, Cv, g = dynamics.terms(q, v)
        u = brake.compensated(M, v, *brake.box(Cv, g))
        np.testing.assert_allclose(tau, u + Cv + g, rtol=1e-9, atol=1e-9 * limit.max())
    # The brakes are used: bang-bang laws reach the limit in some joint.
    if law[0] == "simultaneous":
        assert np.max(np.abs(log.tau) / limit) == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("index", STATE_INDICES[:2])
@pytest.mark.parametrize("smoothing", ["small_region", "oscillation_check"])
def test_smoothing_removes_chattering(runs, dynamics, smoothing, index):
    plain = runs.log(PLAIN, index)
    smooth = runs.log(("simultaneous", smoothing), index)
    tau_limit = runs.simulator(PLAIN).controller.law.tau_limit
    assert chattering(plain, dynamics, tau_limit) > 10
    assert chattering(smooth, dynamics, tau_limit) == 0


def test_small_region_brakes_to_rest_where_wrist_axes_align():
    """Regression: the per-joint fade of (3.11) kicked the 7e-5 kg·m² wrist mode of this state to
    132 rad/s; the common fade factor stops it."""
    # Drawn within 0.6 of the joint limits (seed 2, third draw); q6 ≈ 0 aligns joints 5 and 7.
    q0 = [0.03940009, 0.98321649, 0.98113761, -0.45704744, 1.51041224, -0.07311143, 0.68987287]
    signs = np.array([1.0, -1, -1, -1, 1, -1, -1])
    simulator = BrakingSimulator(BrakingParams(smoothing="small_region"), max_time=0.5)
    log = simulator.run(q0, signs * simulator.robot.limits.velocity)
    assert log.stopped
    assert np.all(np.abs(log.v[log.stop_index :]) <= simulator.rest_velocity)


def test_log_is_consistent(runs, robot):
    law = ("simultaneous", "oscillation_check")
    log, simulator = runs.log(law, 0), runs.simulator(law)
    q0, v0 = runs.states[0]
    N, dt = len(log.t), simulator.control_period
    assert log.q.shape == log.v.shape == log.tau.shape == (N, 7) and log.ee.shape == (N, 3)
    np.testing.assert_allclose(log.t, dt * np.arange(N), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(log.q[0], q0)
    np.testing.assert_array_equal(log.v[0], v0)
    # tau[k] is the law at the state logged at t_k (held over [t_k, t_k+1)); the last row repeats.
    controller = simulator.controller
    for k in range(N - 1):
        x = np.concatenate([log.q[k], log.v[k]])
        np.testing.assert_allclose(log.tau[k], controller.torque(x), rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(log.tau[-1], log.tau[-2])
    np.testing.assert_allclose(log.ee, robot.ee_positions(log.q), atol=1e-12)
    assert log.stop_distance == pytest.approx(np.linalg.norm(log.ee[log.stop_index] - log.ee[0]))
    assert 0.01 < log.stop_distance < 0.5


def test_plant_matches_an_independent_integration(runs, dynamics):
    """The plant between ticks: M q̈ + C q̇ + g = τ_k, integrated here with scipy instead."""
    law = ("hypercube", "oscillation_check")
    log = runs.log(law, 1)
    dt = runs.simulator(law).control_period

    def f(_, x, tau):
        M, Cv, g = dynamics.terms(x[:7], x[7:])
        return np.concatenate([x[7:], np.linalg.solve(M, tau - Cv - g)])

    for k in (0, 1, 20, 40):
        x = np.concatenate([log.q[k], log.v[k]])
        sol = solve_ivp(f, (0, dt), x, args=(log.tau[k],), rtol=1e-11, atol=1e-12)
        x_next = np.concatenate([log.q[k + 1], log.v[k + 1]])
        np.testing.assert_allclose(x_next, sol.y[:, -1], rtol=0, atol=1e-6)


def test_reused_simulator_repeats_runs(runs, braking_states):
    law = ("simultaneous", "small_region")
    first = runs.log(law, 2)
    runs.log(law, 3)  # another run in between
    again = runs.simulator(law).run(*braking_states[2])
    for field in dataclasses.fields(first):
        np.testing.assert_array_equal(getattr(again, field.name), getattr(first, field.name))


def test_time_cap():
    simulator = BrakingSimulator(BrakingParams(controller="joint_damping"), max_time=0.02)
    q0 = np.zeros(7)
    log = simulator.run(q0, simulator.robot.limits.velocity)
    assert not log.stopped and log.stop_index is None
    assert np.isnan(log.stop_time)
    assert len(log.t) == 21 and log.t[-1] == pytest.approx(0.02)
    assert log.stop_distance == pytest.approx(np.linalg.norm(log.ee[-1] - log.ee[0]))


def test_at_rest_from_the_start_holds_gravity(runs, dynamics):
    law = ("hypercube", "oscillation_check")
    simulator = runs.simulator(law)
    q0 = runs.states[1][0]
    log = simulator.run(q0, np.zeros(7))
    assert log.stop_index == 1
    _, _, g = dynamics.terms(q0, np.zeros(7))
    np.testing.assert_allclose(log.tau[0], g, atol=1e-12)
    np.testing.assert_allclose(log.q[-1], q0, atol=1e-9)


def test_simulate_braking_matches_simulator(runs):
    # Default params: simultaneous + oscillation_check.
    log = simulate_braking(*runs.states[0])
    reference = runs.log(("simultaneous", "oscillation_check"), 0)
    np.testing.assert_array_equal(log.tau, reference.tau)
    assert log.stop_time == reference.stop_time


def test_integrator_accuracy_is_converged(runs):
    """Tightening the accuracy by 100x moves the stop pose by well under a micrometre·rad."""
    law = ("simultaneous", "oscillation_check")
    reference = runs.log(law, 0)
    tight = BrakingSimulator(BrakingParams(), accuracy=1e-10).run(*runs.states[0])
    assert tight.stop_index == reference.stop_index
    np.testing.assert_allclose(tight.q, reference.q, rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    ("q", "v", "match"),
    [
        (np.zeros(7), np.zeros(6), r"state: v must have shape \(7,\)"),
        (np.full(7, np.nan), np.zeros(7), "state: q must be finite"),
        (np.full(7, 2.5), np.zeros(7), r"state: q\[1\] .* outside the joint limits"),
        (np.zeros(7), np.full(7, 2.0), r"state: v\[0\] .* outside the velocity limits"),
    ],
)
def test_run_rejects_bad_state(runs, q, v, match):
    with pytest.raises(DrakeBrakeError, match=match):
        runs.simulator(PLAIN).run(q, v)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rest_velocity": 0.0}, "rest_velocity must be > 0"),
        ({"settle": -0.1}, "settle must be ≥ 0"),
        ({"max_time": 0.0}, "max_time must be > 0"),
        ({"accuracy": 1.0}, r"accuracy must be in \(0, 1\)"),
        ({"model": "/nonexistent.urdf"}, "robot model: no such file"),
    ],
)
def test_simulator_rejects_bad_arguments(kwargs, match):
    with pytest.raises(DrakeBrakeError, match=match):
        BrakingSimulator(BrakingParams(), **kwargs)


def test_damping_of_wrong_length_is_rejected():
    with pytest.raises(DrakeBrakeError, match=r"braking\.damping: needs 7 gains"):
        BrakingSimulator(BrakingParams(controller="joint_damping", damping=[1.0] * 6))
