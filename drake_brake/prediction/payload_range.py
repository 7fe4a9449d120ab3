"""A prediction for every payload of the declared range, not only the one the model carries.

The safety layer is told that the payload mass lies in [lo, hi] (known.payload_mass); its model
(the braking controller's, the law's, the inner predictor's) carries the midpoint (truth.py). The
inner prediction is therefore the stop of the midpoint arm, and with the true payload at an end of
the range the real stop differs: the braking controller computes its torque with the *midpoint*
model, τ = law(M_mid, C q̇_mid, g_mid, q̇), and that torque then drives the arm with the true
payload, M_true q̈ = τ − C q̇_true − g_true. A heavier arm than the model gets less deceleration
(the law's torque box counted on a smaller g and M) and stops later and further.

PayloadRangePredictor adds the stops of the range's ends to the inner prediction: for each end
model (a plant carrying the payload of that mass, truth.payload_plant) it integrates exactly that
closed loop — every control period the law on the midpoint model's M, C q̇, g at the predicted
state, held (zero-order hold, as the controller), and one classical RK4 step of the end model's
forward dynamics over the period (Dynamics.rk4_step) — as prediction/exact.py does for the
nominal case. The returned Prediction holds the inner prediction's rows, then each end's path
(sampled every `sample_ticks` control periods, and its rest state): the trigger's minimum
distance over the rows then covers the midpoint and both ends. Why the ends suffice: M, C q̇ and g
are affine in the payload mass (truth.model_payload: the payload's spatial inertia is
proportional to it), so the gravity and inertia mismatch is largest at an end; the stop is not
proven monotone in the mass, but over the range the braking deceleration lost changes
monotonically with the mismatch, and the midpoint is in the rows as well.

Rest of an end path: every |q̇_i| ≤ v_stop, or — with the braking controller's hold
(rest_velocity given) — the controller's own "done": the law's torque, by the *midpoint* model,
brings every |q̇_i| ≤ rest_velocity within one period (v + T M_mid⁻¹(τ − C q̇_mid − g_mid)). An end
model different from the midpoint never reaches v_stop under the law's dead-beat end (it creeps at
~T·M⁻¹Δg); the controller latches its hold one period after "done", so the path ends one period
after it, and from there the hold's PD term (ω = 200 rad/s by default) keeps the arm within
~|q̇|/ω + (ω² M)⁻¹Δg of the last row (≈ 0.1 mm at the flange for ±1.5 kg on the LWR), which is
not predicted. Without a hold only v_stop ends a path; the creep then does not come to rest, the
stop time is inf and the trigger brakes (the arm would sag for ever).

Measured (tests/test_payload_range.py): on sphere_fast with [0, 3] kg the light end is unstable
under the law of the 1.5 kg model from many states: the wrist's true inertia is far below the
model's, the law's braking torque (dead-beat for the model) overshoots and joint 7 ends in an
oscillation at the torque limit; the true arm with ~0 kg diverges the same way (the simulation
fails). Such an end path never comes to rest, the trigger brakes at once, and the arm stops near
its start: safe, but the range then costs the motion. The remedy is in the controller, not here
(e.g. a law whose M is the range's lightest, which a dead-beat law tolerates up to 2× too light).
The "done" end also ends a path while the true arm may still move (up to ~0.9 rad/s at a light
joint in the tests' state): the hold then stops it over ~|q̇|/ω.

Fails safe: an inner prediction that raises raises here (the BrakingTrajectoryPredictor turns it
into "brake"); one that does not come to rest, or an end path that has not come to rest within
max_time, gives stop_time = inf (the trigger brakes); a non-finite state raises in the law.
stop_time is the longest of the inner's and the ends'. Prediction.t is per row (each path's own
time since braking starts; not monotone across paths). Cost: per end and control period of the
stop, one evaluation of the midpoint terms and four of the end model's (about twice the exact
predictor's cost, on top of the inner predictor's); no model is built in predict.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.braking import Propagation
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    DEFAULT_MAX_TIME,
    DEFAULT_STOP_VELOCITY,
    Prediction,
    Predictor,
    check_predictor_options,
)

DEFAULT_SAMPLE_TICKS = 2  # rows of an end path: every 2 control periods (2 ms at 1 kHz)


class PayloadRangePredictor(Predictor):
    """The inner prediction (the model's midpoint payload) plus the stops of the arm carrying
    each of `ends` (plants of the same robot with the range's extreme payloads) under the
    controller that computes with the midpoint model. Not registered by name: it needs the end
    plants (diagram.add_safety_layer builds them from known.payload_mass)."""

    name = "payload_range"
    supports = frozenset(Propagation)  # it integrates the law itself; the inner one decides

    def __init__(
        self,
        *,
        inner: Predictor,
        ends: Sequence[MultibodyPlant],
        rest_velocity: float | None = None,
        sample_ticks: int = DEFAULT_SAMPLE_TICKS,
        v_stop: float = DEFAULT_STOP_VELOCITY,
        max_time: float = DEFAULT_MAX_TIME,
    ):
        super().__init__(robot=inner.robot, law=inner.law)
        check_predictor_options(2, v_stop, max_time)
        if inner.law is None:
            raise DrakeBrakeError("payload range: the inner predictor has no braking law")
        if not (isinstance(sample_ticks, int | np.integer) and sample_ticks >= 1):
            raise DrakeBrakeError(f"payload range: sample_ticks must be ≥ 1, got {sample_ticks}")
        if rest_velocity is not None and not (np.isfinite(rest_velocity) and rest_velocity > 0):
            raise DrakeBrakeError(f"payload range: rest_velocity must be > 0, got {rest_velocity}")
        n = inner.robot.n
        for plant in ends:
            if plant.num_positions() != n or plant.num_velocities() != n:
                raise DrakeBrakeError(
                    f"payload range: an end model has {plant.num_positions()} positions, "
                    f"the robot {n}"
                )
        self.inner = inner
        self.rest_velocity = None if rest_velocity is None else float(rest_velocity)
        self.sample_ticks = int(sample_ticks)
        self.v_stop = float(v_stop)
        self.max_time = float(max_time)
        self._model = Dynamics(inner.robot.plant)  # what the controller computes with
        self._ends = [Dynamics(plant) for plant in ends]
        self._ticks = int(round(self.max_time / self.law.control_period))
        self._X = np.empty((self._ticks + 1, 2 * n))  # one end path's states, reused

    def end_path(self, index: int, q, v) -> tuple[np.ndarray, np.ndarray, float]:
        """(t, X, stop_time) of end `index` braking from (q, v): every control period's state
        X[k] = [q; v] at t[k] = k·T (all of them, not sampled); stop_time inf if not at rest
        within max_time."""
        n = self.robot.n
        law, model, end = self.law, self._model, self._ends[index]
        period = law.control_period
        rest = self.rest_velocity
        X = self._X
        X[0, :n], X[0, n:] = q, v
        stopped = np.max(np.abs(v)) <= self.v_stop
        k = 0
        while not stopped and k < self._ticks:
            x = X[k]
            M, Cv, g = model.terms(x[:n], x[n:])
            tau = law(M, Cv, g, x[n:])
            done = rest is not None and (
                np.max(np.abs(x[n:] + period * np.linalg.solve(M, tau - Cv - g))) <= rest
            )
            k += 1
            X[k] = end.rk4_step(x, tau, period)
            stopped = done or np.max(np.abs(X[k, n:])) <= self.v_stop
        stop_time = period * k if stopped else np.inf
        return period * np.arange(k + 1), X[: k + 1].copy(), float(stop_time)

    def predict(self, q, v) -> Prediction:
        inner = self.inner.predict(q, v)
        q, v = inner.q[0], inner.v[0]  # checked by the inner predictor
        n = self.robot.n
        ts, Xs = [inner.t], [np.concatenate([inner.q, inner.v], axis=1)]
        stop_time = float(inner.stop_time)
        for index in range(len(self._ends)):
            t, X, stop = self.end_path(index, q, v)
            rows = np.arange(self.sample_ticks, len(t), self.sample_ticks)
            if len(t) > 1 and (len(rows) == 0 or rows[-1] != len(t) - 1):
                rows = np.append(rows, len(t) - 1)  # the rest state
            ts.append(t[rows])
            Xs.append(X[rows])
            stop_time = max(stop_time, stop)
        X = np.concatenate(Xs)
        extra = X[len(inner.t) :, :n]
        ee = np.concatenate([inner.ee, self.robot.ee_positions(extra)]) if len(extra) else inner.ee
        return Prediction(
            t=np.concatenate(ts),
            q=X[:, :n],
            v=X[:, n:],
            stop_time=stop_time,
            ee=ee,
        )
