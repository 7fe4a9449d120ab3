"""The prediction for the payload range (prediction/payload_range.py, diagram.payload_range)."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_brake.braking import BrakingParams, make_law
from drake_brake.diagram import make_diagram
from drake_brake.dynamics import Dynamics
from drake_brake.layer.estimation import latch_velocity
from drake_brake.layer.parts import payload_range
from drake_brake.model import make_model, payload_range_plants
from drake_brake.prediction import (
    ConstantInertiaPredictor,
    ExactPredictor,
    Prediction,
    Predictor,
    VaryingInertiaPredictor,
)
from drake_brake.prediction.payload_range import PayloadRangePredictor, end_predictor
from drake_brake.runner import format_summary, run
from drake_brake.scenario import load_scenario
from drake_brake.systems import BrakingController

PAYLOAD = "payload: {mass: %g, com: [0.0, 0.0, 0.05], inertia: [%g, %g, %g]}"
Q = np.array([-0.2, 0.0, 0.0, -1.401, 0.0, 1.539, 0.0])  # rad, sphere_real's sweep
V = np.array([1.4, 0.3, 0.0, -0.4, 0.0, 0.2, 0.0])  # rad/s


def _scenario(mass: float, known: str = "known: {payload_mass: [0, 3]}", name="sphere_real"):
    moment = 0.001 * mass  # kg·m²: the shipped 2 kg payload's shape
    payload = PAYLOAD % (mass, moment, moment, moment)
    return load_scenario(name, override=f"{{truth: {{{payload}}}, {known}}}")


def _parts(scenario, predictor=VaryingInertiaPredictor, braking=None):
    model = make_model(scenario)
    law = make_law(
        braking or scenario.braking,
        effort_limit=model.robot.limits.effort,
        control_period=scenario.control_period,
        default_damping=model.robot.defaults.damping or None,
    )
    inner = predictor(robot=model.robot, law=law)
    ends = payload_range_plants(scenario)
    return model, law, inner, ends, payload_range(scenario, inner, ends)


def test_zero_width_range_is_not_wrapped():
    scenario = _scenario(2.0, "known: {payload_mass: [2, 2]}")
    assert payload_range_plants(scenario) is None
    _, handles = make_diagram(scenario)
    assert not isinstance(handles.predictor.predictor, PayloadRangePredictor)
    _, handles = make_diagram(_scenario(2.0))
    assert isinstance(handles.predictor.predictor, PayloadRangePredictor)


def test_rows_are_the_inner_prediction_then_each_end():
    _, _, inner, _, wrapped = _parts(_scenario(3.0))
    p = wrapped.predict(Q, V)
    paths = [inner.predict(Q, V)] + [end.predict(Q, V) for end in wrapped.ends]
    starts = np.cumsum([len(path.t) for path in paths])
    assert p.breaks == tuple(int(i) for i in starts[:-1])
    for path, start in zip(paths, [0, *starts[:-1]], strict=True):
        np.testing.assert_array_equal(p.q[start : start + len(path.t)], path.q)
        np.testing.assert_array_equal(p.ee[start : start + len(path.t)], path.ee)
    assert p.stop_time == max(path.stop_time for path in paths)
    # The heavy end (3 kg under the 1.5 kg model's law) stops later and further.
    assert paths[2].stop_time > paths[0].stop_time
    assert np.linalg.norm(paths[2].final_ee - paths[0].final_ee) > 1e-3


@pytest.mark.parametrize(
    "known, atol",
    [
        ("known: {payload_mass: [0, 3]}", 1e-12),
        ("known: {payload_mass: [0, 3], mass_scale: [0.9, 1.1]}", 1e-12),  # four ends
        # The light end takes control-period steps (MAX_INERTIA_RATIO; see below). Without rotor
        # inertia the per-path kernels are 4e-9 rad/s from the reference here, as they were
        # before paths were joined into one call.
        (
            "known: {payload_mass: [0, 3]}, "
            "robot: {model: package://drake_brake_models/lwr4plus.urdf}",
            1e-8,
        ),
    ],
)
def test_one_compiled_call_for_every_path_gives_each_paths_rows(known, atol, random_states):
    """Compiled bang-bang paths run as one call (kernel/varying_inertia.py CompiledRange): the
    rows, breaks and stop time of the paths predicted one by one, to the bit, and the Python
    reference's to 1e-9; from rest, and with −0.0 in q (the ends start from the inner's row 0)."""
    scenario = _scenario(2.0, known)
    _, _, _, _, compiled = _parts(scenario, predictor=_compiled_varying_inertia)
    _, _, _, _, reference = _parts(scenario)
    assert compiled._kernel is not None and reference._kernel is None
    robot = compiled.robot
    states = random_states(robot, 6) + [(Q, np.zeros(robot.n)), (np.where(Q == 0, -0.0, Q), V)]
    for q, v in states:
        p, r = compiled.predict(q, v), reference.predict(q, v)
        inner = compiled.inner.predict(q, v)
        paths = [inner] + [end.predict(inner.q[0], inner.v[0]) for end in compiled.ends]
        assert p.breaks == r.breaks == tuple(np.cumsum([len(x.t) for x in paths])[:-1].tolist())
        for name in ("t", "q", "v", "ee"):
            one_by_one = np.concatenate([getattr(x, name) for x in paths])
            np.testing.assert_array_equal(getattr(p, name), one_by_one)
            np.testing.assert_allclose(getattr(p, name), getattr(r, name), rtol=1e-9, atol=atol)
        assert p.stop_time == max(x.stop_time for x in paths)
        assert p.stop_time == pytest.approx(r.stop_time, rel=1e-9, abs=1e-12)
    drawn = compiled.predict(Q, V)
    compiled.track_end_effector(False)  # a diagram without Meshcat
    p = compiled.predict(Q, V)
    assert p.ee.shape == (0, 3) and p.breaks == drawn.breaks
    np.testing.assert_array_equal(p.q, drawn.q)


def _compiled_varying_inertia(**kwargs):
    return VaryingInertiaPredictor(**kwargs, compiled=True)


def test_the_ends_are_predicted_by_the_inner_kind_where_it_can_follow_another_arm():
    scenario = _scenario(3.0)
    _, _, _, _, wrapped = _parts(scenario)
    assert all(isinstance(end, VaryingInertiaPredictor) for end in wrapped.ends)
    assert all(end.world is not None for end in wrapped.ends)
    # Smoothed joint damping (oscillation_check, its default) is not linear for frozen terms: its
    # ends are integrated (exact). Unsmoothed, they are world_damping.py's closed form.
    damping = BrakingParams(controller="joint_damping")
    _, _, _, _, wrapped = _parts(scenario, braking=damping)
    assert all(isinstance(end, ExactPredictor) for end in wrapped.ends)
    model, law, _, ends, _ = _parts(scenario, braking=damping)
    with pytest.raises(Exception, match="needs braking.smoothing none"):
        VaryingInertiaPredictor(robot=model.robot, law=law, world=Dynamics(ends[0]))
    plain = BrakingParams(controller="joint_damping", smoothing="none")
    for predictor in (VaryingInertiaPredictor, ConstantInertiaPredictor):
        _, _, _, _, wrapped = _parts(scenario, predictor=predictor, braking=plain)
        assert all(isinstance(end, VaryingInertiaPredictor) for end in wrapped.ends)
        assert all(end.world is not None and end.latch is not None for end in wrapped.ends)


@pytest.mark.parametrize("end", [0, 1])
def test_an_end_against_its_exact_integration(end):
    """The varying-inertia end path (steps of 2Δ, the end arm's acceleration under the model's
    law) against the RK4 integration of the same closed loop every control period; measured
    over 20 random states of the drive arm: ≤ 1.1 mm at the flange."""
    scenario = _scenario(3.0)
    model, law, inner, ends, wrapped = _parts(scenario)
    latch = wrapped.ends[end].latch
    exact = end_predictor(
        ExactPredictor(robot=model.robot, law=law), Dynamics(ends[end]), latch=latch
    )
    p_exact, p_end = exact.predict(Q, V), wrapped.ends[end].predict(Q, V)
    assert np.isfinite(p_exact.stop_time) and np.isfinite(p_end.stop_time)
    np.testing.assert_allclose(p_end.final_ee, p_exact.final_ee, rtol=0, atol=2e-3)


def _plane_ends():
    """plane (drive arm, unsmoothed joint damping, constant-inertia inner) with [0, 3] kg."""
    scenario = _scenario(3.0, name="plane")
    model, law, _, _, wrapped = _parts(scenario, predictor=ConstantInertiaPredictor)
    return model, law, wrapped.ends


@pytest.mark.slow
def test_joint_damping_ends_against_their_exact_integration():
    """world_damping.py's closed form (the controller's hold period by period, terms frozen over
    midpoint steps of 2 × 0.02 s) against RK4 of the same closed loop every period, with the same
    latch: 20 random drive-arm states, both ends of [0, 3] kg. Measured: ≤ 0.51 mm at the flange
    along the path, stop times within 1 ms (one period: the latch's creep bound is frozen)."""
    model, law, ends = _plane_ends()
    limits = model.robot.limits
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(0.8 * limits.position_lower, 0.8 * limits.position_upper)
        v = rng.uniform(-0.9, 0.9, 7) * limits.velocity
        for end in ends:
            exact = ExactPredictor(robot=model.robot, law=law, world=end.world, latch=end.latch)
            p_exact, p_end = exact.predict(q, v), end.predict(q, v)
            assert np.isfinite(p_exact.stop_time) and np.isfinite(p_end.stop_time)
            assert abs(p_end.stop_time - p_exact.stop_time) <= 2e-3
            rows = np.rint(p_end.t / law.control_period).astype(int)  # whole periods
            rows = np.minimum(rows, len(p_exact.t) - 1)
            gap = np.linalg.norm(p_end.ee - p_exact.ee[rows], axis=1)
            assert gap.max() <= 1e-3
            np.testing.assert_allclose(p_end.final_ee, p_exact.final_ee, rtol=0, atol=1e-3)


def test_joint_damping_end_fails_safe():
    """Not at rest within max_time: stop_time inf (the trigger brakes); a non-finite state
    raises (the BrakingTrajectoryPredictor turns it into "brake")."""
    model, law, ends = _plane_ends()
    world, latch = ends[1].world, ends[1].latch
    short = VaryingInertiaPredictor(
        robot=model.robot, law=law, world=world, latch=latch, max_time=0.02
    )
    assert short.predict(Q, V).stop_time == np.inf
    with pytest.raises(Exception, match="finite"):
        ends[1].predict(Q, np.full(7, np.nan))


def test_heavy_end_against_a_continuous_simulation():
    """The drive arm with the 3 kg payload, a continuous plant integrated with error control,
    braked by the BrakingController of the midpoint (1.5 kg) model with its hold, against the
    wrapper's 3 kg path: within 3 mm at the flange (the path ends where the hold latches; the
    hold then stops the arm within ~|q̇|/ω)."""
    scenario = _scenario(3.0)
    model, law, _, ends, wrapped = _parts(scenario)
    p_hi = wrapped.ends[1].predict(Q, V)
    builder = DiagramBuilder()
    plant = builder.AddSystem(ends[1])
    controller = builder.AddSystem(
        BrakingController(
            plant=model.robot.plant,
            law=law,
            rest_velocity=latch_velocity(scenario, model.robot, ends),
        )
    )
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    controller.GetInputPort("fired").FixValue(
        controller.GetMyContextFromRoot(context), np.array([1.0])
    )
    plant.SetPositionsAndVelocities(plant.GetMyContextFromRoot(context), np.concatenate([Q, V]))
    integrator = simulator.get_mutable_integrator()
    integrator.set_target_accuracy(1e-8)
    integrator.set_maximum_step_size(1e-3)
    simulator.Initialize()
    simulator.AdvanceTo(p_hi.stop_time + 0.2)
    q_true = plant.GetPositions(plant.GetMyContextFromRoot(context))
    np.testing.assert_allclose(model.robot.ee_position(q_true), p_hi.final_ee, rtol=0, atol=3e-3)


class _Failing(Predictor):
    name = "failing_stub"

    def predict(self, q, v) -> Prediction:
        raise RuntimeError("inner failed")


def test_fails_safe():
    scenario = _scenario(3.0)
    model, law, inner, ends, wrapped = _parts(scenario)
    stub = _Failing(robot=model.robot, law=None)
    stub.law = law
    with pytest.raises(RuntimeError, match="inner failed"):
        PayloadRangePredictor(inner=stub, ends=wrapped.ends).predict(Q, V)
    short = VaryingInertiaPredictor(
        robot=model.robot, law=law, world=Dynamics(ends[1]), max_time=0.01
    )
    p = PayloadRangePredictor(inner=inner, ends=[short]).predict(Q, V)
    assert p.stop_time == np.inf  # an end not at rest within max_time: the trigger brakes
    other_law = make_law(
        scenario.braking, effort_limit=model.robot.limits.effort, control_period=0.001
    )
    with pytest.raises(Exception, match="share the inner's robot and law"):
        PayloadRangePredictor(
            inner=inner, ends=[VaryingInertiaPredictor(robot=model.robot, law=other_law)]
        )


@pytest.mark.slow
@pytest.mark.parametrize("mass", [0.0, 3.0])
def test_payload_at_the_ends_of_the_range_does_not_collide(mass):
    s = run(_scenario(mass)).summary
    assert s["braked"] and not s["collided"] and not s["payload_bound_exceeded"]
    assert s["final_distance_m"] > load_scenario("sphere_real").threshold
    assert s["hold_time_s"] is not None and s["drift_after_rest_m"] < 2e-3


def test_payload_beyond_range_is_flagged():
    s = run(_scenario(4.0, "known: {payload_mass: [0, 3]}, duration: 0.05")).summary
    assert s["payload_bound_exceeded"]


def test_light_end_without_a_drive_train_takes_control_period_steps():
    """Measured, not wanted: on the data-sheet arm (no rotor inertia) a 1.5 kg model payload is
    up to ~20× the 0 kg wrist's inertia in some direction; the law's torque over-drives that arm,
    and the end path is taken in control periods (MAX_INERTIA_RATIO) and may not come to rest:
    the trigger then brakes (stop_time inf), safe but early."""
    data_sheet = "robot: {model: package://drake_brake_models/lwr4plus.urdf}"
    _, _, _, _, wrapped = _parts(_scenario(3.0, f"known: {{payload_mass: [0, 3]}}, {data_sheet}"))
    q = np.array([0.0, 0.35, 0.0, -0.5, 0.0, 0.5, 0.0])
    v = np.array([0.316, -0.53, -1.231, -1.296, 1.338, 1.591, 0.411])  # rad/s
    light = wrapped.ends[0]
    light.predict(q, v)
    assert light._ratio > 2.0


def test_a_mass_scale_range_predicts_its_corners():
    """known.mass_scale × known.payload_mass: one end arm per corner, the model at the middle."""
    scenario = _scenario(2.0, "known: {payload_mass: [0, 3], mass_scale: [0.9, 1.1]}")
    plants = payload_range_plants(scenario)
    assert len(plants) == 4
    q = np.array(scenario.motion.initial)
    masses = [Dynamics(p).mass_matrix(q) for p in plants]
    model = make_model(scenario)
    M = Dynamics(model.robot.plant).mass_matrix(q)
    # M is affine in the scale and the payload mass: the model is the corners' mean.
    np.testing.assert_allclose(np.mean(masses, axis=0), M, rtol=1e-12, atol=1e-12)
    only_scale = load_scenario("sphere_fast", override="known: {mass_scale: [0.9, 1.1]}")
    assert len(payload_range_plants(only_scale)) == 2


def test_links_heavier_than_the_model_within_the_declared_scale_do_not_collide():
    heavier = "truth: {mass_scale: 1.1}"
    beyond = run(load_scenario("sphere_fast", override=f"{{{heavier}}}")).summary
    declared = run(
        load_scenario("sphere_fast", override=f"{{{heavier}, known: {{mass_scale: [0.9, 1.1]}}}}")
    ).summary
    assert beyond["mass_scale_bound_exceeded"] and not declared["mass_scale_bound_exceeded"]
    assert "link mass scale 1.1 outside the declared range [1, 1]" in format_summary(beyond)
    assert not declared["collided"]
    # Measured: 15 mm inside ε unless declared, 0.3 mm with it (the prediction's own error).
    assert declared["final_distance_m"] > beyond["final_distance_m"] + 0.01
    assert declared["final_distance_m"] > load_scenario("sphere_fast").threshold - 2e-3
