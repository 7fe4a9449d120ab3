"""The ε guarantee, stated once, and which law × predictor pairings carry it.

**The guarantee.** In a world within the scenario's declared bounds (no `*_bound_exceeded`
flag), a run whose law × predictor pairing carries the guarantee comes, from the trigger on,
no further inside ε than its stop came closer over the tick before the trigger:

    min_{t ≥ t_k} d(t) ≥ ε − approach_per_tick,   approach_per_tick = max(0, D(x_k−1) − D(x_k)),

t_k the trigger tick, d the true robot–obstacle distance, D(x) the smallest true distance along
the stop from the state x (the exact predictor's, from the run's logged true states). The
allowance is one tick's because the decision is taken once per control period: the tick
before the trigger found the stop from x_k−1 outside ε, and braking from x_k ends that much
closer. (The true distance's own drop over that tick is smaller while the arm speeds up: the
stop grows with the speed.)

Assumptions: the pairing's d̂ is no larger than the closest distance along the real stop (why
each pairing does or does not: PAIRINGS; measured in docs/guarantee.md); the braking torque
can hold the arm up (no `braking_gravity_ratio` warning); the obstacles are where the scene
declares them (moving ones within their declared motion).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


@dataclasses.dataclass(frozen=True)
class Pairing:
    """Whether a law × predictor pairing carries the guarantee, and why (not)."""

    carried: bool
    reason: str  # why it does not, or what carries it

    def as_dict(self) -> dict:
        return {"carried": self.carried, "reason": self.reason}


ANY = "*"  # a table entry for every smoothing
EXACT = Pairing(
    True,
    "the exact predictor integrates the law's held torque on the model (RK4 at the control "
    "period), its stop is the run's up to the integrator; 5 rigid-body evaluations a control "
    "period of the stop, against the varying-inertia predictor's 1 to 2 every Δ",
)
FROZEN = Pairing(
    False, "constant inertia freezes M over the whole stop: optimistic where M grows along it"
)
MIDPOINT = "varying inertia, midpoint rule: its error is second order in Δ"
# (law, predictor, smoothing or ANY): Pairing. docs/guarantee.md gives the argument and the
# measurements behind each entry; a closed-form pairing is carried only with the smoothing
# it was measured with.
PAIRINGS: dict[tuple[str, str, str], Pairing] = {
    ("simultaneous", "constant_inertia", ANY): FROZEN,
    ("simultaneous", "varying_inertia", "oscillation_check"): Pairing(
        True, f"{MIDPOINT}, measured on the safe side at Δ = 0.01 s"
    ),
    ("simultaneous", "exact", ANY): EXACT,
    ("hypercube", "constant_inertia", ANY): FROZEN,
    ("hypercube", "varying_inertia", ANY): Pairing(
        False,
        "the hypercube's bang-bang torque follows M's modes, which a step of Δ holds as they "
        "were at its start: optimistic, first order in Δ",
    ),
    ("hypercube", "exact", ANY): EXACT,
    ("joint_damping", "constant_inertia", ANY): FROZEN,
    ("joint_damping", "varying_inertia", "oscillation_check"): Pairing(
        False,
        "Algorithm 3 decides which of M's modes to bring to rest every control period; a step "
        "of Δ holds the modes, and where two modal masses are close its decisions flip: "
        "optimistic by up to about 1 mm",
    ),
    ("joint_damping", "varying_inertia", "none"): Pairing(
        True,
        f"{MIDPOINT}, below the margin the closed form's continuous −K_d q̇ keeps over the "
        "controller's held one",
    ),
    ("joint_damping", "exact", ANY): EXACT,
}


def pairing(controller: str, predictor: str, smoothing: str) -> Pairing:
    """The pairing's entry in PAIRINGS (its smoothing's, else the one for ANY). A pairing not
    in it (another smoothing than the one a closed form was measured with, a law or predictor
    registered outside the project) does not carry the guarantee."""
    entry = PAIRINGS.get((controller, predictor, smoothing))
    if entry is None:
        entry = PAIRINGS.get((controller, predictor, ANY))
    if entry is None:
        return Pairing(
            False,
            f"not established: no measurement of {controller} ({smoothing}) × {predictor} "
            "(drake_brake.guarantee)",
        )
    return entry


def trigger_index(t: np.ndarray, trigger_time: float | None) -> int | None:
    """The control tick of the log t (s) at which the trigger fired (None: it did not)."""
    if trigger_time is None or len(t) == 0:
        return None
    return int(np.argmin(np.abs(t - trigger_time)))


def distance_approach_per_tick(
    t: np.ndarray, distance: np.ndarray, trigger_time: float | None
) -> float | None:
    """m, ≥ 0: how much closer the true distance came over the control period that ended at
    the trigger tick, max(0, d(t_k−1) − d(t_k)) (t_k the trigger tick): the approach of the
    arm's closest point as it was. A proxy of approach_per_tick that misses the stop's own
    growth while the arm speeds up (the stop from t_k is longer than the one from t_k−1)."""
    k = trigger_index(t, trigger_time)
    if k is None:
        return None
    return float(max(0.0, distance[k - 1] - distance[k])) if k > 0 else 0.0


def stop_distance(reference, distance_at, t0: float, q: np.ndarray, v: np.ndarray) -> float:
    """m: the smallest true distance along the `reference` predictor's stop from (q, v) at time
    t0 (distance_at(times, Q) → the distance at each row, the obstacles posed at its time)."""
    p = reference.predict(q, v)
    return float(np.min(distance_at(t0 + p.t, p.q)))


def approach_per_tick(
    reference, distance_at, t: np.ndarray, q: np.ndarray, v: np.ndarray, trigger_time
) -> float | None:
    """m, ≥ 0: how much closer the stop came over the control period that ended at the trigger
    tick t_k: max(0, D(x_k−1) − D(x_k)), D(x) the smallest true distance along the stop from
    the logged true state x (stop_distance, `reference` the exact predictor: the law's
    zero-order hold integrated on the model). The tick before the trigger decided not to brake
    from x_k−1; braking from x_k instead ends this much closer. None without a trigger; 0 when
    it fired at the first tick."""
    k = trigger_index(t, trigger_time)
    if k is None:
        return None
    if k == 0:
        return 0.0
    before, at = (stop_distance(reference, distance_at, t[j], q[j], v[j]) for j in (k - 1, k))
    return float(max(0.0, before - at)) if math.isfinite(before - at) else None


def guarantee_margin(
    t: np.ndarray,
    distance: np.ndarray,
    trigger_time: float | None,
    threshold: float,
    approach: float | None,
) -> float | None:
    """m: min_{t ≥ t_trigger} d(t) − (ε − approach_per_tick); ≥ 0 where the run kept the
    guarantee, None without a trigger."""
    if trigger_time is None or approach is None:
        return None
    after = distance[t >= trigger_time - 1e-12]
    if len(after) == 0:
        return None
    return float(np.min(after) - (threshold - approach))


def guarantee_summary(scenario, t, distance, trigger_time, approach, drop) -> dict:
    """The summary's guarantee figures (runner.summarize): whether the run's pairing carries
    the guarantee (None without braking), its allowance (approach_per_tick, and the true
    distance's own drop beside it) and its margin, m (None without a trigger)."""
    b = scenario.braking
    found = (
        pairing(b.controller, scenario.predictor.name, b.smoothing)
        if scenario.braking_enabled
        else None
    )
    margin = guarantee_margin(t, distance, trigger_time, scenario.threshold, approach)
    return {
        "guarantee": found.as_dict() if found is not None else None,
        "approach_per_tick_m": _finite(approach),
        "distance_approach_per_tick_m": _finite(drop),
        "guarantee_margin_m": _finite(margin),
    }


def _finite(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def format_guarantee(summary: dict) -> list[str]:
    """The printed summary's line: whether the run's pairing carries the guarantee, and how far
    the run stayed outside its allowance."""
    g = summary.get("guarantee")
    if g is None:
        return []
    line = "  ε guarantee: " + ("carried" if g["carried"] else "NOT carried")
    line += f" by this pairing ({g['reason']})"
    margin, approach = summary.get("guarantee_margin_m"), summary.get("approach_per_tick_m")
    if margin is not None and approach is not None:
        side = "above" if margin >= 0.0 else "BELOW"
        line += (
            f"; this run stayed {1e3 * abs(margin):.2f} mm {side} ε − one tick's approach "
            f"({1e3 * approach:.2f} mm)"
        )
    return [line]
