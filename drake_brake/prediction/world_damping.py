"""Joint damping braking another arm than the model (an end of a declared payload range), over one
step of frozen terms: the varying-inertia predictor's DAMPING step with a `world`.

The controller computes ũ = law.compensated(M, q̇, box) from the model (its smoothing included)
and holds it for a control period T; the world arm answers M_w q̈ = ũ + δ, with
δ = (C q̇ + g) − (C_w q̇ + g_w) the model's compensation against the world's own terms. With M,
the box, M_w and δ frozen over the step, each period's motion under the held torque is exact
(constant acceleration), so the rows are the controller's zero-order hold, period by period, as
the exact predictor integrates it, without its model evaluations:

- unsaturated and unsmoothed (ũ = −K_d q̇): the period map q̇ ↦ q̇ + T M_w⁻¹(−K_d q̇ + δ) is
  linear; in the generalized eigenbasis of (K_d, M_w) (K_d φ = λ M_w φ, Φᵀ M_w Φ = I; λ ≥ 0, a
  tiny wrist gain is a λ near 0 and needs no special case) each coordinate is the scalar
  recurrence z ← (1 − Tλ) z + T Φᵀδ, summed in closed form over the step's periods (powers and
  cumulative sums of (1 − Tλ)); it creeps towards K_d⁻¹δ instead of rest;
- a joint whose −K_d q̇_i leaves the box gets the box's bound, a constant: the same recurrence
  with its gain 0 and the bound added to δ, for as long as no joint changes side (a few
  restarts per brake: joints leave saturation one by one).
Only for braking.smoothing none (UNSMOOTHED_ONLY).

The path ends where the braking controller latches its hold (HoldLatch: done, or creeping with
the creep bound frozen at the step's start), one period later as the controller does, or where
every |q̇_i| ≤ v_stop.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_brake.braking import BrakingLaw
from drake_brake.braking.latch import HoldLatch
from drake_brake.dynamics import Dynamics, decouple, generalized_eigh
from drake_brake.errors import DrakeBrakeError

# With a smoothing the law is not linear in q̇ for a fixed clipping pattern. Frozen terms then
# follow the exact predictor badly (oscillation_check's dead-beat end), even at steps so short
# that they cost nearly as much as exact: such laws' ends stay exact.
UNSMOOTHED_ONLY = (
    "varying_inertia: joint damping on another arm than the model (a payload range) needs "
    "braking.smoothing none, not '%s'; use exact"
)


@dataclasses.dataclass(frozen=True)
class FrozenTerms:
    """What one step holds fixed: the model's M (and modes), the law's box, the world's M_w and
    the torque mismatch δ, and the latch's creep bound (None without a latch)."""

    M: np.ndarray
    modes: tuple[np.ndarray, np.ndarray]
    box: tuple[np.ndarray, np.ndarray]
    M_w: np.ndarray
    delta: np.ndarray
    creep_bound: np.ndarray | None


def freeze(law: BrakingLaw, model: Dynamics, world: Dynamics, latch, q, v) -> FrozenTerms:
    """The terms at (q, v): 2 model evaluations (the model's, the world's), and the latch's."""
    M, Cv, g = model.terms(q, v)
    M_w, Cv_w, g_w = world.terms(q, v)
    bound = latch.creep_bound(q, v, Cv, g) if latch is not None else None
    return FrozenTerms(M, decouple(M), law.box(Cv, g), M_w, (Cv + g) - (Cv_w + g_w), bound)


class WorldDamping:
    """The world arm's rows over one step of frozen terms, a row per control period."""

    def __init__(self, *, law: BrakingLaw, latch: HoldLatch | None, v_stop: float):
        self.law = law
        self.latch = latch
        self.v_stop = float(v_stop)
        self.T = law.control_period
        if law.params.smoothing != "none":
            raise DrakeBrakeError(UNSMOOTHED_ONLY % law.params.smoothing)

    def periods(self, f: FrozenTerms, v0: np.ndarray, count: int):
        """(t, Δq, q̇) after each of up to `count` periods from q̇0 (rows (K,), (K, n), (K, n)),
        and whether the path ends at the last row (latched or at rest)."""
        n = len(v0)
        dq, v = np.zeros(n), v0
        ts, dqs, vs = [np.zeros(0)], [np.zeros((0, n))], [np.zeros((0, n))]
        done, end = 0, False
        while done < count and not end:
            t, d, V, end = self._linear_run(f, v, count - done)
            if not np.isfinite(V[-1]).all():
                raise DrakeBrakeError("prediction: the payload-range end's motion is not finite")
            ts.append(done * self.T + t)
            dqs.append(dq + d)
            vs.append(V)
            done, dq, v = done + len(t), dq + d[-1], V[-1]
        return np.concatenate(ts), np.concatenate(dqs), np.concatenate(vs), end

    def _latched(self, f: FrozenTerms, V: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Per row (q̇, ũ): whether the controller latches its hold there (HoldLatch.done with
        the model's M, or creeping under the step's bound)."""
        if self.latch is None:
            return np.zeros(len(V), dtype=bool)
        m_Q, Q = f.modes
        V_next = V + self.T * (((U @ Q) / m_Q) @ Q.T)
        rest = self.latch.rest_velocity
        latched = np.max(np.abs(V_next), axis=1) <= rest
        if f.creep_bound is not None:
            latched |= np.all(np.abs(V) <= f.creep_bound, axis=1)
        return latched

    def _linear_run(self, f: FrozenTerms, v0: np.ndarray, count: int):
        """The closed form of up to `count` periods of the unsmoothed law, while each joint stays
        as it is at q̇0: clipped to the same side of the box (a constant torque) or free
        (ũ_i = −K_d,i q̇_i). Cut at the first row that latches, rests or changes that pattern
        (from there the next run starts)."""
        K = self.law.damping
        u_min, u_max = f.box
        u0 = -K * v0
        low, high = u0 < u_min, u0 > u_max
        gains = np.where(low | high, 0.0, K)  # a clipped joint: constant torque, no feedback
        bias = f.delta + np.where(low, u_min, 0.0) + np.where(high, u_max, 0.0)
        lam, phi = generalized_eigh(np.diag(gains), f.M_w)
        r = 1.0 - self.T * np.maximum(lam, 0.0)  # λ ≥ 0: K_d ≥ 0, M_w > 0 (rounding only)
        z0, c = phi.T @ (f.M_w @ v0), phi.T @ bias
        k = np.arange(count + 1)[:, None]
        R = r[None, :] ** k  # (count+1, n): r^j, j = 0..count
        S = np.cumsum(R, axis=0) - R  # Σ_{i<j} r^i
        V = (R * z0 + (self.T * S) * c) @ phi.T  # q̇_j, row 0 = q̇0
        # Δq_j = T Σ_{i<j} q̇_i + (T/2)(q̇_j − q̇0): each period's constant acceleration.
        DQ = self.T * (np.cumsum(V, axis=0) - V) + (0.5 * self.T) * (V - v0)
        U = -K * V
        U_held = np.where(low, u_min, np.where(high, u_max, U))
        ended = self._latched(f, V[:-1], U_held[:-1])  # at row j: the step to j+1 still happens
        ended |= np.max(np.abs(V[1:]), axis=1) <= self.v_stop
        changed = ((U[1:] < u_min) != low) | ((U[1:] > u_max) != high) | ~np.isfinite(U[1:])
        hits = np.flatnonzero(ended | np.any(changed, axis=1))
        last = int(hits[0]) + 1 if hits.size else count
        end = bool(hits.size) and bool(ended[last - 1])
        return self.T * k[1 : last + 1, 0], DQ[1 : last + 1], V[1 : last + 1], end
