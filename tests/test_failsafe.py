"""The fail-safe of the safety path: a system that raises (SystemExit too: pydrake's failed
assertions) makes the run brake and report the failure, instead of ending it."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_brake.braking import BrakingParams, make_law
from drake_brake.prediction import make_predictor
from drake_brake.prediction.base import Predictor
from drake_brake.runner import format_summary, run
from drake_brake.scenario import load_scenario
from drake_brake.systems import BrakingController

FAIL_FROM_CALL = 100


class FailingPredictor(Predictor):
    """The scenario's predictor, until its FAIL_FROM_CALL-th call: from then on it ends the way
    pydrake's failed assertions do (SystemExit, which `except Exception` misses)."""

    name = "failing"

    def __init__(self, *, robot, law):
        self.inner = make_predictor("varying_inertia", robot=robot, law=law)
        self.supports = self.inner.supports
        super().__init__(robot=robot, law=law)
        self.calls = 0

    def predict(self, q, v):
        self.calls += 1
        if self.calls >= FAIL_FROM_CALL:
            raise SystemExit("SetPositions(): condition 'AllFinite(q)' failed")
        return self.inner.predict(q, v)


@pytest.mark.parametrize("after_trigger", [False, True])
def test_a_predictor_ending_in_system_exit_brakes_the_run_and_is_reported(after_trigger):
    override = f"{{duration: 0.4, predictor: {{after_trigger: {str(after_trigger).lower()}}}}}"
    scenario = load_scenario("sphere", override=override)
    r = run(scenario, predictor_factory=lambda robot, law: FailingPredictor(robot=robot, law=law))
    s = r.summary
    # Call 1 is the run's warm-up (runner._warm_up), calls 2 and 3 are at t = 0
    # (initialization and the first periodic update): the 100th call is at tick 97, long
    # before the sphere would have been near.
    assert s["braked"] and s["trigger_time_s"] == pytest.approx(0.097)
    failure = s["safety_failures"]["predictor"]
    # Predicting after the trigger, every tick from then on failed (the last logged tick's
    # update is never run: the run ends at rest + settle); by default it stops at the latch.
    ticks = round((r.t[-1] - 0.097) / 0.001) if after_trigger else 1
    assert failure["count"] == ticks
    assert failure["first"].startswith("t = 0.0970 s: SystemExit: SetPositions()")
    assert "WARNING: the predictor failed on" in format_summary(s)
    assert not s["collided"]


def test_a_braking_controller_given_no_state_keeps_its_last_torque_and_reports(robot):
    law = make_law(
        BrakingParams(),
        effort_limit=robot.limits.effort,
        control_period=0.001,
        default_damping=np.zeros(7),
    )
    dut = BrakingController(plant=robot.plant, law=law)
    simulator = Simulator(dut)
    dut.GetInputPort("state").FixValue(simulator.get_mutable_context(), np.full(14, np.nan))
    simulator.AdvanceTo(0.0035)  # the run goes on: initialization and 4 ticks
    torque = dut.GetOutputPort("actuation").Eval(simulator.get_context())
    assert np.all(torque == 0.0)  # the last torque sent: none yet, the initial zeros
    assert dut.failures.count == 5
    assert dut.failures.first.startswith("t = 0.0000 s: DrakeBrakeError: ")
