"""BrakingController: the braking law as a LeafSystem, sampled and held at the control rate."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_brake.braking import BrakingParams, make_law
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, load_defaults  # noqa: E402
from drake_brake.systems import BrakingController

LWR_DAMPING = load_defaults(DEFAULT_MODEL).damping  # the LWR's own gains

LAWS = [
    ("joint_damping", "none"),
    ("hypercube", "oscillation_check"),
    ("simultaneous", "none"),
    ("simultaneous", "small_region"),
    ("simultaneous", "oscillation_check"),
]


@pytest.fixture(scope="module", params=LAWS, ids=["-".join(law) for law in LAWS])
def setup(request, robot):
    controller, smoothing = request.param
    params = BrakingParams(controller=controller, smoothing=smoothing)
    dut = BrakingController(plant=robot.plant, law=_make(robot, params))
    # The reference: the same law evaluated directly (its own law object, the robot's dynamics).
    law = _make(robot, params)
    return dut, law


def _make(robot, params, control_period=0.001):
    return make_law(
        params,
        effort_limit=robot.limits.effort,
        control_period=control_period,
        default_damping=LWR_DAMPING,
    )


def _states(robot, count=3, seed=21):
    rng = np.random.default_rng(seed)
    lim = robot.limits
    q = rng.uniform(lim.position_lower, lim.position_upper, size=(count, 7))
    v = rng.uniform(-1, 1, size=(count, 7)) * lim.velocity
    return list(np.hstack([q, v]))


def _expected(law, dynamics, x):
    M, Cv, g = dynamics.terms(x[:7], x[7:])
    return law(M, Cv, g, x[7:])


def test_ports(setup):
    dut, _ = setup
    assert dut.num_input_ports() == 1 and dut.num_output_ports() == 1
    assert dut.get_input_port(0).get_name() == "state"
    assert dut.GetInputPort("state").size() == 14
    assert dut.get_output_port(0).get_name() == "actuation"
    assert dut.GetOutputPort("actuation").size() == 7
    # The output is state: no direct feedthrough, so the plant -> controller loop is algebraic-free.
    assert not dut.HasDirectFeedthrough(input_port=0, output_port=0)


def test_periodic_update_at_control_rate(setup):
    dut, law = setup
    attribute = dut.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attribute.period_sec() == law.control_period == 0.001
    assert attribute.offset_sec() == 0.0


def test_initialization_computes_the_law(setup, robot, dynamics):
    dut, law = setup
    for x in _states(robot):
        context = dut.CreateDefaultContext()
        dut.GetInputPort("state").FixValue(context, x)
        np.testing.assert_array_equal(dut.GetOutputPort("actuation").Eval(context), np.zeros(7))
        dut.ExecuteInitializationEvents(context)
        tau = dut.GetOutputPort("actuation").Eval(context)
        np.testing.assert_allclose(tau, _expected(law, dynamics, x), rtol=1e-12, atol=1e-12)
        assert np.all(np.abs(tau) <= law.tau_limit)
        np.testing.assert_allclose(dut.torque(x), tau, rtol=1e-12, atol=1e-12)


def test_torque_is_held_between_ticks(setup, robot, dynamics):
    dut, law = setup
    x1, x2 = _states(robot, count=2, seed=22)
    tau1, tau2 = _expected(law, dynamics, x1), _expected(law, dynamics, x2)
    assert np.linalg.norm(tau1 - tau2) > 1e-3  # the two states do ask for different torques
    context = dut.CreateDefaultContext()
    port = dut.GetInputPort("state")
    port.FixValue(context, x1)
    dut.ExecuteInitializationEvents(context)
    # A new measurement alone does not change the output ...
    port.FixValue(context, x2)
    np.testing.assert_allclose(dut.GetOutputPort("actuation").Eval(context), tau1, rtol=1e-12)
    # ... the periodic update does.
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().value())
    np.testing.assert_allclose(
        dut.GetOutputPort("actuation").Eval(context), tau2, rtol=1e-12, atol=1e-12
    )


def test_zero_order_hold_in_a_simulator(setup, robot, dynamics):
    """Tick k samples the state at t_k = k·dt and holds the torque over [t_k, t_k+1).

    Drake applies the update of tick k at the start of the step leaving t_k, so right after
    AdvanceTo(t_k) the output still holds tick k−1's torque.
    """
    dut, law = setup
    dt = law.control_period
    x1, x2, x3 = _states(robot, count=3, seed=23)
    tau1, tau2, tau3 = (_expected(law, dynamics, x) for x in (x1, x2, x3))
    assert min(np.linalg.norm(tau1 - tau2), np.linalg.norm(tau2 - tau3)) > 1e-3
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    port = dut.GetInputPort("state")
    actuation = dut.GetOutputPort("actuation")

    def check(tau):
        np.testing.assert_allclose(actuation.Eval(context), tau, rtol=1e-12, atol=1e-12)

    port.FixValue(context, x1)
    simulator.Initialize()
    check(tau1)
    simulator.AdvanceTo(0.5 * dt)  # tick 0 sampled x1
    check(tau1)
    port.FixValue(context, x2)
    simulator.AdvanceTo(dt)
    check(tau1)
    simulator.AdvanceTo(1.5 * dt)  # tick 1 sampled x2
    check(tau2)
    port.FixValue(context, x3)
    simulator.AdvanceTo(1.99 * dt)
    check(tau2)
    simulator.AdvanceTo(2.5 * dt)
    check(tau3)


def test_control_period_is_the_laws(robot):
    law = _make(robot, BrakingParams(), control_period=0.004)
    dut = BrakingController(plant=robot.plant, law=law)
    assert dut.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.004
    assert dut.law is law  # the object built outside, shared with the predictor


def test_rejects_a_law_for_another_arm(robot):
    law = make_law(BrakingParams(), effort_limit=[50.0, 30.0, 10.0], control_period=0.001)
    with pytest.raises(DrakeBrakeError, match="braking: law has 3 joints, plant 7"):
        BrakingController(plant=robot.plant, law=law)


# --- the stop that holds ------------------------------------------------------------------------

REST = 0.01  # rad/s
Q_STOP = np.array([0.3, 0.6, -0.2, -1.1, 0.4, 0.9, 0.1])


def _holding_controller(robot):
    law = _make(robot, BrakingParams())
    dut = BrakingController(plant=robot.plant, law=law, rest_velocity=REST, hold_frequency=200.0)
    context = dut.CreateDefaultContext()
    return dut, law, context


def _tick(dut, context, x, fired):
    dut.GetInputPort("state").FixValue(context, x)
    dut.GetInputPort("fired").FixValue(context, [fired])
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return dut.GetOutputPort("actuation").Eval(context), dut.GetOutputPort("holding").Eval(context)


def test_the_hold_latches_once_fired_and_at_rest_and_never_releases(robot, dynamics):
    dut, law, context = _holding_controller(robot)
    assert [dut.get_input_port(i).get_name() for i in range(2)] == ["state", "fired"]
    at_rest = np.concatenate([Q_STOP, np.full(7, 0.5 * REST)])
    moving = np.concatenate([Q_STOP, np.full(7, 0.5)])
    # Not fired: the law, whatever the velocity.
    tau, holding = _tick(dut, context, at_rest, 0.0)
    assert holding[0] == 0.0
    np.testing.assert_allclose(tau, _expected(law, dynamics, at_rest), rtol=1e-12, atol=1e-12)
    # Fired but moving: still the law.
    tau, holding = _tick(dut, context, moving, 1.0)
    assert holding[0] == 0.0
    np.testing.assert_allclose(tau, _expected(law, dynamics, moving), rtol=1e-12, atol=1e-12)
    # Fired and at rest: holds at this configuration.
    tau, holding = _tick(dut, context, at_rest, 1.0)
    assert holding[0] == 1.0
    M, Cv, g = dynamics.terms(Q_STOP, at_rest[7:])
    np.testing.assert_allclose(tau, M @ (-400.0 * at_rest[7:]) + Cv + g, rtol=1e-12, atol=1e-12)
    # Pushed away (and "fired" gone, and moving fast): PD back to the stop, gravity compensated.
    dq = np.array([0.001, -0.002, 0.0005, 0.001, -0.001, 0.002, -0.003])
    v = np.array([0.05, -0.02, 0.01, 0.0, 0.03, -0.04, 0.02])
    tau, holding = _tick(dut, context, np.concatenate([Q_STOP + dq, v]), 0.0)
    assert holding[0] == 1.0
    M, Cv, g = dynamics.terms(Q_STOP + dq, v)
    expected = np.clip(M @ (-(200.0**2) * dq - 400.0 * v) + Cv + g, -law.tau_limit, law.tau_limit)
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(tau - g) > 0.1  # the PD term acts
    # Clipped to the braking torque limits, however far it is pushed.
    tau, _ = _tick(dut, context, np.concatenate([Q_STOP + 100 * dq, v]), 0.0)
    assert np.all(np.abs(tau) <= law.tau_limit) and np.any(np.abs(tau) == law.tau_limit)


def test_the_hold_latches_when_the_law_says_the_arm_stops_this_tick(robot, dynamics):
    """If at t_k−1 the law, by the model, brought every |q̇_i| ≤ rest_velocity, the hold takes
    over at t_k even when the arm (a heavier truth) still creeps faster than that."""
    dut, law, context = _holding_controller(robot)
    slow = np.concatenate([Q_STOP, np.full(7, 3 * REST)])  # the law stops this in one tick
    tau, holding = _tick(dut, context, slow, 1.0)
    assert holding[0] == 0.0
    np.testing.assert_allclose(tau, _expected(law, dynamics, slow), rtol=1e-12, atol=1e-12)
    creeping = np.concatenate([Q_STOP, np.full(7, 2 * REST)])
    _, holding = _tick(dut, context, creeping, 1.0)
    assert holding[0] == 1.0


def test_the_latch_takes_each_joints_own_rest_velocity(robot, dynamics):
    """rest_velocity per joint (with noise: diagram.latch_velocity, the estimate's σ): at rest
    means every joint within its own speed; a joint just above its own, though below another
    joint's, is not at rest (the law's next step may then be "done", one tick later)."""
    law = _make(robot, BrakingParams())
    rest = np.array([0.01, 0.04, 0.03, 0.04, 0.02, 0.03, 0.01])
    dut = BrakingController(plant=robot.plant, law=law, rest_velocity=rest)
    np.testing.assert_array_equal(dut.rest_velocity, rest)
    for scale, latched in ((0.9, 1.0), (1.1, 0.0)):
        v = np.zeros(7)
        v[4] = scale * rest[4]  # below rest[1] either way
        context = dut.CreateDefaultContext()
        _, holding = _tick(dut, context, np.concatenate([Q_STOP, 0.9 * rest * (v == 0) + v]), 1.0)
        assert holding[0] == latched, scale
    with pytest.raises(DrakeBrakeError, match=r"rest_velocity must be > 0 rad/s \(one, or 7"):
        BrakingController(plant=robot.plant, law=law, rest_velocity=rest[:3])


def test_the_hold_holds_a_weight_beyond_the_scaled_limit(robot, dynamics):
    """At limit_scale 0.1 the shoulder's weight at Q_STOP is beyond 0.1·τ_max: the held torque
    there is the gravity compensation, up to τ_max (BrakingLaw.torque_limit), not the scaled
    limit that would let the arm sink."""
    law = _make(robot, BrakingParams(limit_scale=0.1))
    dut = BrakingController(plant=robot.plant, law=law, rest_velocity=REST)
    context = dut.CreateDefaultContext()
    x = np.concatenate([Q_STOP, np.zeros(7)])
    _, g = dynamics.terms(Q_STOP, np.zeros(7))[1:]
    heavy = np.abs(g) > law.tau_limit
    assert heavy[1]
    tau, holding = _tick(dut, context, x, 1.0)
    assert holding[0] == 1.0
    np.testing.assert_allclose(tau, g, rtol=1e-12, atol=1e-9)
    assert np.all(np.abs(tau[heavy]) > law.tau_limit[heavy])


def _counting(dut):
    """dut's model evaluations, counted (the Python path: Dynamics.terms per law torque)."""
    calls = []
    terms = dut._dynamics.terms
    dut._dynamics.terms = lambda q, v: calls.append(q.copy()) or terms(q, v)
    return calls


def test_before_fired_the_torque_is_computed_only_when_read(robot, dynamics):
    """With the hold, a tick before ``fired`` only samples the state: the law is evaluated when
    ``actuation`` is read (the switch reads it once fired), from the sampled state, and once."""
    dut, law, context = _holding_controller(robot)
    x1, x2 = _states(robot, count=2, seed=31)
    calls = _counting(dut)
    dut.GetInputPort("state").FixValue(context, x1)
    dut.GetInputPort("fired").FixValue(context, [0.0])
    dut.ExecuteInitializationEvents(context)  # computed: the torque held should one fail
    assert len(calls) == 1
    for _ in range(3):
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    assert len(calls) == 1
    dut.GetInputPort("state").FixValue(context, x2)  # the sample, not the input, decides
    for _ in range(2):
        tau = dut.GetOutputPort("actuation").Eval(context)
        np.testing.assert_allclose(tau, _expected(law, dynamics, x1), rtol=1e-12, atol=1e-12)
    assert len(calls) == 2
    # Once fired is seen the update computes: this tick's torque (and the previous tick's,
    # computed again for its failure log).
    tau, _ = _tick(dut, context, x2, 1.0)
    np.testing.assert_allclose(tau, _expected(law, dynamics, x2), rtol=1e-12, atol=1e-12)
    assert len(calls) == 4
    assert dut.failures.count == 0


def test_an_on_demand_torque_that_fails_holds_the_last_one_and_is_logged(robot, dynamics):
    """A sampled state the law cannot brake from (not finite): the output is the torque last
    computed (initialization's here), and the next update logs the failure at its tick."""
    dut, law, context = _holding_controller(robot)
    (x,) = _states(robot, count=1, seed=32)
    bad = x.copy()
    bad[9] = np.nan
    _tick(dut, context, x, 0.0)
    dut.ExecuteInitializationEvents(context)
    context.SetTime(0.004)
    tau, _ = _tick(dut, context, bad, 0.0)
    np.testing.assert_allclose(tau, _expected(law, dynamics, x), rtol=1e-12, atol=1e-12)
    assert dut.failures.count == 0
    context.SetTime(0.005)
    _tick(dut, context, bad, 1.0)
    assert dut.failures.count == 2  # the sample's, and this tick's own
    assert dut.failures.first.startswith("t = 0.0040 s: ")


def test_without_rest_velocity_there_is_no_hold(robot):
    dut = BrakingController(plant=robot.plant, law=_make(robot, BrakingParams()))
    assert dut.num_input_ports() == 1 and dut.num_output_ports() == 1


def test_hold_gains_are_checked(robot):
    law = _make(robot, BrakingParams())
    with pytest.raises(DrakeBrakeError, match="hold.frequency must be ≤ 0.5 / control_period"):
        BrakingController(plant=robot.plant, law=law, rest_velocity=REST, hold_frequency=501.0)
    with pytest.raises(DrakeBrakeError, match="rest_velocity must be > 0"):
        BrakingController(plant=robot.plant, law=law, rest_velocity=0.0)


COMPILED_LAWS = LAWS + [("joint_damping", "oscillation_check"), ("joint_damping", "small_region")]


@pytest.mark.parametrize(
    "controller, smoothing", COMPILED_LAWS, ids=["-".join(law) for law in COMPILED_LAWS]
)
def test_compiled_torque_equals_the_python_law_where_joints_take_tau_max(
    robot, dynamics, controller, smoothing
):
    """limit_scale 0.2 and a gravity margin: at these states some joints take τ_max
    (BrakingLaw.torque_limit); the compiled torque switches where the Python law does."""
    params = BrakingParams(controller=controller, smoothing=smoothing, limit_scale=0.2)
    law = make_law(
        params,
        effort_limit=robot.limits.effort,
        control_period=0.001,
        default_damping=LWR_DAMPING,
        gravity_margin=0.05 * robot.limits.effort,
    )
    dut = BrakingController(plant=robot.plant, law=law, compiled=True)
    states = _states(robot, count=8, seed=24)
    switched = [
        np.any(law.torque_limit(dynamics.terms(x[:7], x[7:])[2]) > law.tau_limit) for x in states
    ]
    assert 0 < sum(switched) < len(states)
    for x in states:
        context = dut.CreateDefaultContext()
        dut.GetInputPort("state").FixValue(context, x)
        dut.ExecuteInitializationEvents(context)
        tau = dut.GetOutputPort("actuation").Eval(context)
        np.testing.assert_allclose(tau, _expected(law, dynamics, x), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize(
    "controller, smoothing", COMPILED_LAWS, ids=["-".join(law) for law in COMPILED_LAWS]
)
def test_compiled_torque_equals_the_python_law(robot, dynamics, controller, smoothing):
    """compiled=True: the chain kernel's terms, and for simultaneous braking the compiled law
    (kernel/bang_bang.py law_torque); the torque is the Python law's to rounding."""
    law = _make(robot, BrakingParams(controller=controller, smoothing=smoothing))
    dut = BrakingController(plant=robot.plant, law=law, compiled=True)
    expected_note = "compiled"
    if controller == "hypercube":
        expected_note = (
            "compiled terms; python: braking law 'hypercube' runs in Python (compiled: "
            "simultaneous, joint_damping)"
        )
    assert dut.kernel_note == expected_note
    assert BrakingController(plant=robot.plant, law=law).kernel_note == "python"
    for x in _states(robot, count=5, seed=23):
        context = dut.CreateDefaultContext()
        dut.GetInputPort("state").FixValue(context, x)
        dut.ExecuteInitializationEvents(context)
        tau = dut.GetOutputPort("actuation").Eval(context)
        np.testing.assert_allclose(tau, _expected(law, dynamics, x), rtol=1e-9, atol=1e-9)
