"""A prediction for every payload of the declared range, not only the one the model carries.

The safety layer is told that the payload mass lies in [lo, hi] (known.payload_mass); its model
(the braking controller's, the law's, the inner predictor's) carries the midpoint (truth.py). The
inner prediction is therefore the stop of the midpoint arm. With the true payload elsewhere in
the range the real stop differs: the braking controller computes its torque with the *midpoint*
model, τ = law(M_mid, C q̇_mid, g_mid, q̇), and that torque drives the arm with the true payload,
M_true q̈ = τ − C q̇_true − g_true. A heavier arm than the model gets less deceleration (the
law's torque box counted on a smaller g and M) and stops later and further.

PayloadRangePredictor adds the stops of the range's ends to the inner prediction: one predictor
per end (end_predictor), the varying-inertia one where it can follow another arm than its model:
- the bang-bang laws, when the inner predictor is varying-inertia: the law's torque from the
  model, the end arm's acceleration from its own M, C q̇, g, re-evaluated every step;
- unsmoothed joint damping, whatever the inner kind (plane's constant inertia included):
  world_damping.py, the controller's hold period by period in closed form over steps of frozen
  terms (M_w q̈ = ũ + δ, linear in q̇ per clipping pattern): close to the exact one at a
  fraction of its cost (DAMPING_END_STEP; tests/test_payload_range.py holds the two within
  1 mm at the flange on random drive-arm states);
else the exact one (RK4 of the end arm under the law's held torque, every control period):
smoothed joint damping (oscillation_check's dead-beat is not linear, and frozen terms follow it
badly, world_damping.UNSMOOTHED_ONLY), the bang-bang laws under another inner kind.
The returned Prediction holds the inner rows, then each end's; `breaks` marks where each end's
path starts (a segment across a break is no motion). The trigger's minimum distance over the
rows then covers the midpoint and both ends.

Why the ends: M, C q̇ and g are affine in the payload mass (truth.model_payload: the payload's
spatial inertia is proportional to it), so the torque mismatch the law does not know is largest
at an end, and it grows monotonically with the distance from the midpoint. The stop is not proven
monotone in the mass; the midpoint is in the rows as well. Measured against continuous
simulations of the end arms in tests/test_payload_range.py.

Fails safe: a predictor that raises raises here (the BrakingTrajectoryPredictor turns it into
"brake"); stop_time is the longest of the paths', inf (brake) if any path does not come to rest.
Prediction.t is per row, each path's own time since braking starts (not monotone across a break).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from drake_brake.braking import Propagation
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction.base import (
    DEFAULT_MAX_TIME,
    DEFAULT_STOP_VELOCITY,
    Prediction,
    Predictor,
)
from drake_brake.prediction.exact import ExactPredictor
from drake_brake.prediction.varying_inertia import VaryingInertiaPredictor

# s: joint damping's end paths take midpoint steps of 2Δ with this Δ (frozen terms, two
# evaluations a step): half the evaluations of Δ = 0.01 s, and still within the 1 mm of the
# exact paths that tests/test_payload_range.py holds; a longer Δ is not.
DAMPING_END_STEP = 0.02


def end_predictor(inner: Predictor, world: Dynamics, *, latch: HoldLatch | None) -> Predictor:
    """A predictor of the arm `world` braking under the law computed on inner's model: the
    varying-inertia one where it can follow another arm (the bang-bang laws when the inner one is
    varying-inertia; unsmoothed joint damping whatever the inner kind: world_damping.py), else
    exact.

    latch: the braking controller's hold latch (None without a hold). An end arm does not come
    to rest under the law of another model — it creeps — but the controller latches its hold
    (braking/latch.py), and the hold then stops it within ~|q̇|/ω. The end path ends there."""
    law = inner.law
    if law.propagation is Propagation.DAMPING and law.params.smoothing == "none":
        # The exact predictor's rest rule (v_stop, the latch), the rows of the controller's hold.
        return VaryingInertiaPredictor(
            robot=inner.robot,
            law=law,
            step=DAMPING_END_STEP,
            v_stop=getattr(inner, "v_stop", DEFAULT_STOP_VELOCITY),
            max_time=getattr(inner, "max_time", DEFAULT_MAX_TIME),
            scheme="midpoint",
            world=world,
            latch=latch,
            compiled=getattr(inner, "compiled", False),
        )
    if isinstance(inner, VaryingInertiaPredictor) and law.propagation is not Propagation.DAMPING:
        v_stop = inner.v_stop if latch is None else max(inner.v_stop, latch.rest_velocity)
        return VaryingInertiaPredictor(
            robot=inner.robot,
            law=law,
            step=inner.step,
            v_stop=v_stop,
            max_time=inner.max_time,
            scheme=inner.scheme,
            world=world,
            latch=latch,
            compiled=getattr(inner, "compiled", False),
        )
    compiled = getattr(inner, "compiled", False)
    return ExactPredictor(robot=inner.robot, law=law, world=world, latch=latch, compiled=compiled)


class PayloadRangePredictor(Predictor):
    """The inner prediction (the model's midpoint payload) plus one path per end of the range,
    each predicted by its own predictor (end_predictor). Not registered by name: it needs the
    end models (diagram.payload_range builds them from known.payload_mass)."""

    name = "payload_range"
    supports = frozenset(Propagation)  # the inner and the end predictors decide

    def __init__(self, *, inner: Predictor, ends: Sequence[Predictor]):
        super().__init__(robot=inner.robot, law=inner.law)
        if inner.law is None:
            raise DrakeBrakeError("payload range: the inner predictor has no braking law")
        for end in ends:
            if end.robot.n != inner.robot.n or end.law is not inner.law:
                raise DrakeBrakeError(
                    "payload range: every end predictor must share the inner's robot and law"
                )
        self.inner = inner
        self.ends = tuple(ends)
        self._kernel = self._compiled_paths()

    def _compiled_paths(self):
        """kernel/varying_inertia.py's CompiledRange of the inner and end paths when all of them
        are compiled bang-bang varying-inertia loops of one model and law, else
        None: each path predicts on its own."""
        paths = (self.inner, *self.ends)
        kernels = [getattr(p, "_kernel", None) for p in paths]
        if not all(isinstance(p, VaryingInertiaPredictor) for p in paths) or None in kernels:
            return None  # (and a Python-only run does not import numba)
        from drake_brake.kernel.varying_inertia import CompiledRange

        return CompiledRange.of(kernels)

    @property
    def kernel_note(self) -> str:
        """Which path the inner and the end predictors run ("compiled", or "python: why")."""
        notes = [p.kernel_note for p in (self.inner, *self.ends)]
        if len(set(notes)) == 1:
            return notes[0]
        return f"inner {notes[0]}; ends " + ", ".join(notes[1:])

    def track_end_effector(self, on: bool) -> None:
        super().track_end_effector(on)
        for predictor in (self.inner, *self.ends):
            predictor.track_end_effector(on)

    def predict(self, q, v) -> Prediction:
        if self._kernel is not None:
            return self._compiled_predict(q, v)
        inner = self.inner.predict(q, v)
        q, v = inner.q[0], inner.v[0]  # checked by the inner predictor
        paths = [inner] + [end.predict(q, v) for end in self.ends]
        breaks, start = [], 0
        for path in paths[:-1]:
            start += len(path.t)
            breaks.append(start)
        return Prediction(
            t=np.concatenate([p.t for p in paths]),
            q=np.concatenate([p.q for p in paths]),
            v=np.concatenate([p.v for p in paths]),
            stop_time=float(max(p.stop_time for p in paths)),
            ee=np.concatenate([p.ee for p in paths]),
            breaks=tuple(breaks),
        )

    def _compiled_predict(self, q, v) -> Prediction:
        """predict by one compiled call for every path (the same rows: CompiledRange)."""
        q, v = self.inner._check(q, v)
        t, Qs, V, stop, breaks = self._kernel(q, v)
        bounds = [0, *breaks.tolist(), len(t)]
        paths = (self.inner, *self.ends)
        if any(p.end_effector for p in paths):
            parts = zip(paths, bounds[:-1], bounds[1:], strict=True)
            ee = np.concatenate([p.end_effector_path(Qs[a:b]) for p, a, b in parts])
        else:  # a diagram without Meshcat: no path is drawn
            ee = np.zeros((0, 3))
        return Prediction(t=t, q=Qs, v=V, stop_time=stop, ee=ee, breaks=tuple(bounds[1:-1]))
