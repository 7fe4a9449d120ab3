"""MomentumObserver and detection/momentum.py: Cᵀq̇ against the kinetic energy's gradient, the
residual against its definition, an external torque recovered, the alarm latched."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from drake_brake.detection import momentum
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import add_robot, exclude_self_collisions
from drake_brake.systems.momentum_observer import MomentumObserver

MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
T = 1e-3  # s
GAIN = 50.0  # 1/s
Q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])


@pytest.fixture(scope="module")
def plant():
    plant = MultibodyPlant(0.0)
    add_robot(plant, model=MODEL)
    plant.Finalize()
    return plant


def _states(n_states, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, (n_states, 7)), rng.uniform(-2.0, 2.0, (n_states, 7))


def test_coriolis_transpose_is_the_kinetic_energys_gradient(plant, monkeypatch):
    dynamics, gradient = Dynamics(plant), momentum.KineticEnergyGradient(plant)
    Q, V = _states(20)
    fast = [momentum.coriolis_transpose_v(dynamics, q, v) for q, v in zip(Q, V, strict=True)]
    reference = [gradient(q, v) for q, v in zip(Q, V, strict=True)]
    np.testing.assert_allclose(fast, reference, atol=1e-7)
    # Broken on purpose (a coarse difference): the check sees it.
    monkeypatch.setattr(momentum, "DIFFERENCE_STEP", 0.2)
    coarse = [momentum.coriolis_transpose_v(dynamics, q, v) for q, v in zip(Q, V, strict=True)]
    assert np.max(np.abs(np.subtract(coarse, reference))) > 1e-4


def _feed(dut, X, U):
    """The observer's residual at every tick of a log: X[k] measured at tick k, U[k] held from
    tick k to k + 1 (so read at tick k + 1)."""
    context = dut.CreateDefaultContext()
    out = []
    for k in range(len(X)):
        context.SetTime(k * T)
        dut.GetInputPort("state").FixValue(context, X[k])
        dut.GetInputPort("actuation").FixValue(context, U[k - 1] if k else np.zeros(7))
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context).value())
        out.append(dut.GetOutputPort("residual").Eval(context).copy())
    return np.array(out), context


def _path(seed=3, ticks=120):
    """A smooth joint path and arbitrary torques: the definition holds for any sequence."""
    rng = np.random.default_rng(seed)
    t = np.arange(ticks)[:, None] * T
    a, w = rng.uniform(0.2, 0.8, 7), rng.uniform(2.0, 6.0, 7)
    q = Q0 + a * np.sin(w * t)
    v = a * w * np.cos(w * t)
    return np.hstack([q, v]), rng.uniform(-20.0, 20.0, (ticks, 7))


def test_the_residual_is_its_definition_at_every_tick(plant, monkeypatch):
    X, U = _path()
    reference = momentum.residual_reference(plant, X[:, :7], X[:, 7:], U, np.full(7, GAIN), T)
    dut = MomentumObserver(plant=plant, gain=GAIN, floor=1e9, period=T)
    residual, _ = _feed(dut, X, U)
    assert np.max(np.abs(reference)) > 1.0  # arbitrary torques: far from zero
    np.testing.assert_allclose(residual, reference, atol=1e-8)
    # Broken on purpose (Cᵀq̇ left out): the check sees it.
    monkeypatch.setattr(
        "drake_brake.systems.momentum_observer.coriolis_transpose_v",
        lambda d, q, v, terms=None: 0 * v,
    )
    broken, _ = _feed(MomentumObserver(plant=plant, gain=GAIN, floor=1e9, period=T), X, U)
    assert np.max(np.abs(broken - reference)) > 1e-3


def test_with_latency_the_state_is_paired_with_the_torque_sent_that_many_ticks_before(plant):
    """latency_ticks = 2: the torque read at tick k acts on the measured arm over the ticks
    k + 1 to k + 2; the observer pairs it there and gives the residual of the torque that
    acted. The history starts at zero, so the first torques acting are zero here too."""
    X, U = _path()
    U[:2] = 0.0
    reference = momentum.residual_reference(plant, X[:, :7], X[:, 7:], U, np.full(7, GAIN), T)
    read = np.vstack([U[1:], np.zeros((1, 7))])  # read[k - 1] = U[k]: sent a tick early
    read = np.vstack([read[1:], np.zeros((1, 7))])  # and one more: two ticks of latency
    dut = MomentumObserver(plant=plant, gain=GAIN, floor=1e9, period=T, latency_ticks=2)
    residual, _ = _feed(dut, X, read)
    np.testing.assert_allclose(residual, reference, atol=1e-8)
    unpaired, _ = _feed(MomentumObserver(plant=plant, gain=GAIN, floor=1e9, period=T), X, read)
    assert np.max(np.abs(unpaired - reference)) > 1e-3


def _run(external: np.ndarray | None, duration=0.5, onset=0.3):
    """The arm tracking a joint-space sine with Drake's inverse dynamics, its torque held at
    1 kHz (a drive's zero-order hold), `external` (N·m) applied from `onset` on."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    instance = add_robot(plant, model=MODEL)
    plant.Finalize()
    exclude_self_collisions(plant, scene_graph, instance)
    times = np.linspace(0.0, 1.0, 11)
    knots = np.array([Q0 + 0.3 * np.sin(np.pi * t) for t in times]).T
    source = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.CubicShapePreserving(times, knots, True), 1)
    )
    n = plant.num_velocities()
    gains = (np.full(n, 100.0), np.zeros(n), np.full(n, 20.0))
    controller = builder.AddSystem(InverseDynamicsController(plant, *gains, False))
    hold = builder.AddSystem(ZeroOrderHold(T, n))
    dut = builder.AddSystem(MomentumObserver(plant=plant, gain=GAIN, floor=1.0, period=T))
    builder.Connect(source.get_output_port(), controller.get_input_port_desired_state())
    builder.Connect(plant.get_state_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(controller.get_output_port_control(), hold.get_input_port())
    builder.Connect(hold.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(plant.get_state_output_port(), dut.GetInputPort("state"))
    builder.Connect(hold.get_output_port(), dut.GetInputPort("actuation"))
    if external is not None:
        zero = np.zeros(n)
        step = PiecewisePolynomial.ZeroOrderHold(
            [0.0, onset, 10.0], np.column_stack([zero, external, external])
        )
        pushed = builder.AddSystem(TrajectorySource(step))
        builder.Connect(pushed.get_output_port(), plant.get_applied_generalized_force_input_port())
    log = LogVectorOutput(dut.GetOutputPort("residual"), builder, T)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), Q0)
    simulator.AdvanceTo(duration)
    context = dut.GetMyContextFromRoot(simulator.get_context())
    t, r = (
        log.FindLog(simulator.get_context()).sample_times(),
        log.FindLog(simulator.get_context()).data().T,
    )
    return (
        t,
        r,
        dut.GetOutputPort("contact").Eval(context)[0],
        dut.GetOutputPort("time_detected").Eval(context)[0],
    )


@pytest.mark.slow
def test_it_stays_near_zero_in_free_motion_and_recovers_an_external_torque():
    free_t, free_r, free_contact, _ = _run(None)
    # The held torque's momentum balance holds up to the model terms' trapezoid over a tick.
    assert np.max(np.abs(free_r)) < 0.01 and free_contact == 0.0
    external = np.array([0.0, 5.0, 0.0, -3.0, 0.0, 0.0, 0.0])
    t, r, contact, detected = _run(external)
    np.testing.assert_allclose(r[-1], external, atol=0.01)  # 10 time constants after onset
    # First-order filter from the onset: |r_2| = 5 (1 − e^(−K (t − 0.3))) crosses 1 N·m at
    # 0.3 + ln(5/4)/K = 0.3045 s.
    assert contact == 1.0 and 0.3 < detected < 0.3045 + 2 * T
    np.testing.assert_allclose(
        r[np.searchsorted(t, 0.32), 1], 5.0 * (1 - np.exp(-GAIN * 0.02)), atol=0.05
    )


def test_a_non_finite_state_raises_the_alarm_and_it_latches(plant):
    dut = MomentumObserver(plant=plant, gain=GAIN, floor=1.0, period=T)
    X = np.tile(np.concatenate([Q0, np.zeros(7)]), (3, 1))
    X[1, 2] = np.nan
    _, context = _feed(dut, X, np.zeros((3, 7)))
    assert dut.GetOutputPort("contact").Eval(context)[0] == 1.0
    assert dut.GetOutputPort("time_detected").Eval(context)[0] == pytest.approx(T)
    assert dut.failures.count == 1 and "t = 0.0010 s" in dut.failures.first


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"gain": 0.0}, r"gain \(1/s\) must be > 0"),
        ({"gain": 2000.0}, r"gain · period must be < 1"),
        ({"floor": -1.0}, r"floor \(N·m\) must be ≥ 0"),
        ({"floor": [1.0, 2.0]}, r"7 values or one"),
        ({"velocity_noise": -1.0}, r"velocity_noise must be ≥ 0 rad/s"),
        ({"latency_ticks": 1.5}, r"latency_ticks must be an integer ≥ 0"),
        ({"period": 0.0}, r"momentum observer: period must be in"),
    ],
)
def test_bad_parameters_are_named(plant, kwargs, message):
    with pytest.raises(DrakeBrakeError, match=message):
        MomentumObserver(plant=plant, **{"gain": GAIN, "floor": 1.0, "period": T, **kwargs})
