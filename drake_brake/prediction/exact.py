"""The exact braking prediction: the full nonlinear closed loop, integrated.

Every control period the braking torque is computed by the same BrakingLaw the controller runs, on
the predicted state, and held (zero-order hold); in between the arm's forward dynamics,
q̈ = M⁻¹(τ − C q̇ − g) from the plant's own M, C q̇ and g, are integrated with classical
Runge–Kutta 4 at a fixed sub-step. (Not the plant's EvalTimeDerivatives: the safety model's
plant is registered with a SceneGraph for the distances, and its forward dynamics would then
want geometry, and contact, that a prediction must not have.) It is the reference the
closed-form predictors trade accuracy for speed against, and it tracks the BrakingSimulator
(error-controlled RK3) to well under a millimetre.

With a `world` (another arm than the model: an end of a declared payload range) the law still
computes its torque from the model's M, C q̇, g at the predicted state, as the controller does,
and the world's forward dynamics are integrated under it. Such an arm does not reach v_stop under
the law's end (it creeps); with `latch` (the braking controller's HoldLatch,
braking/latch.py) the path also ends where the controller would latch its hold.
"""

from __future__ import annotations

import numpy as np

from drake_brake.braking import BrakingLaw, Propagation
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    DEFAULT_MAX_TIME,
    DEFAULT_STOP_VELOCITY,
    Prediction,
    Predictor,
    StateCheck,
    check_predictor_options,
    compiled_or_python,
)
from drake_brake.robot import Robot


class ExactPredictor(Predictor):
    """Fixed-step RK4 of the plant under the held braking torque; rest as in BrakingSimulator."""

    name = "exact"
    supports = frozenset(Propagation)  # it integrates the law itself: any law
    compiles = True

    def __init__(
        self,
        *,
        robot: Robot,
        law: BrakingLaw,
        substeps: int = 1,
        v_stop: float = DEFAULT_STOP_VELOCITY,
        max_time: float = DEFAULT_MAX_TIME,
        world: Dynamics | None = None,
        latch: HoldLatch | None = None,
        compiled: bool = False,
    ):
        super().__init__(robot=robot, law=law)
        check_predictor_options(2, v_stop, max_time)
        if world is not None and world.n != robot.n:
            raise DrakeBrakeError(f"exact predictor: world has {world.n} joints, robot {robot.n}")
        if not (isinstance(substeps, int | np.integer) and substeps >= 1):
            raise DrakeBrakeError(
                f"exact predictor substeps must be an integer ≥ 1, got {substeps}"
            )
        self.substeps = int(substeps)
        self.v_stop = float(v_stop)
        self.max_time = float(max_time)
        self._dynamics = Dynamics(robot.plant)
        self.world = world
        self.latch = latch
        self._check = StateCheck(robot)
        self.compiled = bool(compiled)
        self._kernel, self.kernel_note = None, "python"
        if self.compiled:
            self._kernel, self.kernel_note = self._compiled_loop()

    def _compiled_loop(self):
        """(kernel/exact.py's loop, "compiled"), or (None, "python: why not")."""
        from drake_brake.kernel import bang_bang, exact

        why = bang_bang.covers(self.law, bang_bang.EXACT_LAWS)
        if self.latch is not None and self.latch.uncertain:
            why = "a hold latch with uncertain models (joint damping's creep) runs in Python"
        return compiled_or_python(
            why,
            lambda: exact.CompiledExact(
                robot=self.robot,
                law=self.law,
                substeps=self.substeps,
                v_stop=self.v_stop,
                max_time=self.max_time,
                world=None if self.world is None else self.world.plant,
                latch=self.latch,
            ),
        )

    def predict(self, q, v) -> Prediction:
        q, v = self._check(q, v)
        n = self.robot.n
        if self._kernel is not None:
            X, stop = self._kernel(q, v)
            return self._prediction(X, stop if stop >= 0 else None)
        period = self.law.control_period
        h = period / self.substeps
        ticks = int(round(self.max_time / period))
        X = np.empty((ticks + 1, 2 * n))
        X[0, :n], X[0, n:] = q, v
        step = (self.world or self._dynamics).rk4_step
        latch = self.latch
        stop_index = 0 if np.max(np.abs(v)) <= self.v_stop else None
        k = 0
        while stop_index is None and k < ticks:
            x = X[k]
            M, Cv, g = self._dynamics.terms(x[:n], x[n:])
            tau = self.law(M, Cv, g, x[n:])
            done = latch is not None and latch(x[:n], x[n:], M, Cv, g, tau)
            for _ in range(self.substeps):
                x = step(x, tau, h)
            k += 1
            X[k] = x
            if done or np.max(np.abs(x[n:])) <= self.v_stop:
                stop_index = k
        return self._prediction(X[: k + 1], stop_index)

    def _prediction(self, X, stop_index) -> Prediction:
        """The Prediction of the states X (k + 1, 2n), at rest at row stop_index (None: not)."""
        n, period = self.robot.n, self.law.control_period
        Qs = X[:, :n].copy()
        return Prediction(
            t=period * np.arange(len(X)),
            q=Qs,
            v=X[:, n:].copy(),
            stop_time=float(period * stop_index) if stop_index is not None else np.inf,
            ee=self.end_effector_path(Qs),
        )
