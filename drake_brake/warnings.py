"""What a run's figures do not vouch for, as data: each warning a stable `code` (snake_case, for
a program to count and filter on) and a `message` (for a person).

`from_summary` derives them from a run's summary (runner.summarize puts them there as
`warnings`, the printed summary and the campaign's rows read that same list); `at_build` gives
those the scenario alone shows, which `announce` logs when a diagram is built, before a run.
"""

from __future__ import annotations

import dataclasses
import logging

from drake_brake.guarantee import pairing

LOGGER = logging.getLogger("drake_brake.warnings")


@dataclasses.dataclass(frozen=True)
class RunWarning:
    """One warning: `code` names the condition (stable across versions), `message` explains
    it with the run's figures."""

    code: str
    message: str

    def as_dict(self) -> dict:
        return {"code": self.code, "message": self.message}


def baseline_pairing(controller: str, predictor: str, smoothing: str) -> RunWarning | None:
    """The warning of a law × predictor pairing that does not carry the ε guarantee
    (drake_brake.guarantee), None for one that does."""
    found = pairing(controller, predictor, smoothing)
    if found.carried:
        return None
    return RunWarning(
        "baseline_pairing",
        f"{predictor} prediction of {controller} braking ({smoothing}) does not carry the ε "
        f"guarantee ({found.reason}): a baseline, not a safety layer",
    )


def experimental_hold(deadline: bool, overrun: str) -> RunWarning | None:
    """The deadline's experimental ``hold`` (safety/deadline.py): no guarantee for a held d̂."""
    if not (deadline and overrun == "hold"):
        return None
    from drake_brake.safety.deadline import EXPERIMENTAL

    return RunWarning("experimental_overrun_hold", EXPERIMENTAL)


def at_build(scenario) -> list[RunWarning]:
    """What the scenario alone shows, before it runs: a baseline pairing, an experimental hold."""
    if not scenario.braking_enabled:
        return []
    p, b = scenario.predictor, scenario.braking
    found = (
        baseline_pairing(b.controller, p.name, b.smoothing),
        experimental_hold(p.deadline, p.overrun),
    )
    return [w for w in found if w is not None]


class _Once(logging.Filter):
    """Lets each message through once per process: a command builds the same diagram more
    than once (to check it, then to run it)."""

    def __init__(self):
        super().__init__()
        self.seen: set[str] = set()

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        if text in self.seen:
            return False
        self.seen.add(text)
        return True


ONCE = _Once()
LOGGER.addFilter(ONCE)


def announce(warnings: list[RunWarning]) -> None:
    """Logs each warning (once per process) on the `drake_brake.warnings` logger."""
    for w in warnings:
        LOGGER.warning("WARNING [%s]: %s", w.code, w.message)


def _start(s: dict) -> list[RunWarning]:
    if s.get("starts_in_collision"):
        return [
            RunWarning(
                "starts_in_collision",
                f"the arm starts in collision ({s['initial_distance_m']:.4f} m): check "
                "motion.initial and the obstacles",
            )
        ]
    if s.get("starts_within_threshold"):
        return [
            RunWarning(
                "starts_within_threshold",
                f"the arm starts within ε ({s['initial_distance_m']:.4f} m ≤ "
                f"{s['threshold_m']:g} m): the trigger fires at once, the run tests nothing",
            )
        ]
    return []


def _bounds(s: dict) -> list[RunWarning]:
    """The run outside what the safety layer was told of."""
    out = []
    if s.get("latency_bound_exceeded"):
        out.append(
            RunWarning(
                "latency_bound_exceeded",
                f"latency beyond the declared bound ({s['latency_ticks']} ticks, the safety "
                f"layer compensates {s['assumed_latency_ticks']}): this run is outside what "
                "the safety layer covers",
            )
        )
    if s.get("payload_bound_exceeded"):
        lo, hi = s["known_payload_mass_kg"]
        out.append(
            RunWarning(
                "payload_bound_exceeded",
                f"payload {s['payload_mass_kg']:g} kg outside the declared range [{lo:g}, "
                f"{hi:g}] kg: this run is outside what the safety layer covers",
            )
        )
    if s.get("mass_scale_bound_exceeded"):
        lo, hi = s["known_mass_scale"]
        out.append(
            RunWarning(
                "mass_scale_bound_exceeded",
                f"link mass scale {s['mass_scale']:g} outside the declared range [{lo:g}, "
                f"{hi:g}]: this run is outside what the safety layer covers",
            )
        )
    if s.get("model_bound_exceeded"):
        out.append(
            RunWarning(
                "model_bound_exceeded",
                "the simulated arm is another model (truth.model) than the safety layer's: "
                "this run is outside what the safety layer covers",
            )
        )
    separation = s.get("separation") or {}
    if separation.get("speed_bound_exceeded"):
        out.append(
            RunWarning(
                "speed_bound_exceeded",
                "a moving obstacle is faster than its declared speed_bound (peak "
                f"{separation['human_peak_speed_m_s']:.2f} m/s): this run is outside what the "
                "safety layer covers",
            )
        )
    return out


def gravity(s: dict, where: str) -> list[RunWarning]:
    """The arm's weight at the declared ranges' worst end (gravity.GravityCheck's figures in
    `s`) beyond what the motors can hold, or beyond the scaled limit (then the brake takes up to
    τ_max on that joint: BrakingLaw.torque_limit); `where`: "of the run", "of the motion"."""
    effort, braking = s.get("effort_gravity_ratio") or 0.0, s.get("braking_gravity_ratio") or 0.0
    if effort > 1.0:
        return [
            RunWarning(
                "gravity_beyond_effort",
                f"gravity at the declared ranges' worst end needs {effort:.2f}× τ_max on joint "
                f"{s.get('effort_gravity_joint')} at some pose {where}: the motors cannot hold "
                "the arm there, and braking cannot stop it",
            )
        ]
    if braking > 1.0:
        return [
            RunWarning(
                "gravity_beyond_limit_scale",
                f"gravity at the declared ranges' worst end needs {braking:.2f}× "
                f"braking.limit_scale·τ_max on joint {s.get('braking_gravity_joint')} at some "
                f"pose {where}: the brake may use up to τ_max on a joint whose weight the "
                "scaled limit cannot hold",
            )
        ]
    return []


def from_summary(s: dict) -> list[RunWarning]:
    """Every warning of a run, from its summary's figures (runner.summarize): degenerate
    starts, gravity beyond the braking limit (gravity), fail-safes that acted, the run outside
    its declared bounds, the ε guarantee's allowance exceeded (drake_brake.guarantee), a baseline
    pairing, an experimental hold."""
    out = _start(s) + gravity(s, "of the run")
    for name, failure in (s.get("safety_failures") or {}).items():
        out.append(
            RunWarning(
                "safety_failure",
                f"the {name.replace('_', ' ')} failed on {failure['count']} ticks, the "
                f"fail-safe acted (first at {failure['first']})",
            )
        )
    out += _bounds(s)
    margin = s.get("guarantee_margin_m")
    if margin is not None and margin < 0.0:
        carried = (s.get("guarantee") or {}).get("carried")
        out.append(
            RunWarning(
                "guarantee_missed",
                f"from the trigger on the arm came {1e3 * -margin:.2f} mm further inside ε than "
                f"one tick's approach ({1e3 * s['approach_per_tick_m']:.2f} mm) allows"
                + (", although its pairing carries the ε guarantee" if carried else ""),
            )
        )
    if s.get("baseline_prediction"):
        out.append(baseline_pairing(s["controller"], s["predictor"], s["smoothing"]))
    hold = experimental_hold(bool(s.get("deadline_enforced")), s.get("overrun_mode") or "")
    if hold is not None:
        out.append(hold)
    return out


# m: the largest final end-effector error ‖p̂_final − p_final‖ (4.15) the thesis measured over its
# 50 full-speed states (§4.4, LWR-III, simultaneous braking): constant inertia (figure 4.3) and
# the varying-inertia enhancement with a step of 0.01 s (figure 4.4). docs/arms.md cites them.
THESIS_FINAL_ERROR_BOUND = {"constant_inertia": 0.0538, "varying_inertia": 0.0035}
THESIS_STEP = 0.01  # s, the varying-inertia step behind its bound


def prediction_accuracy(s: dict, *, step: float) -> list[RunWarning]:
    """What an accuracy campaign's row (accuracy.CampaignResult.summary) does not vouch for:
    predictions that never came to rest, simulated stops that never did, and a final error
    beyond the thesis' bound for that predictor (`step`: the varying-inertia step, s)."""
    row = f"{s['controller']} × {s['predictor']}"
    out = []
    n, missed = s["n_states"], s["n_prediction_not_at_rest"]
    if missed:
        out.append(
            RunWarning(
                "prediction_not_at_rest",
                f"{row}: {missed} of {n} predictions never came to rest (their final point is "
                "where the prediction gave up, not a stop); the error figures do not vouch for "
                "them",
            )
        )
    if s["n_truth_not_at_rest"]:
        out.append(
            RunWarning(
                "truth_not_at_rest",
                f"{row}: the simulated arm never came to rest in {s['n_truth_not_at_rest']} of "
                f"{n} states; they are left out of the error figures",
            )
        )
    bound = THESIS_FINAL_ERROR_BOUND.get(s["predictor"])
    worst = s["max_final_error_m"]
    if bound is not None and worst is not None and not worst <= bound:
        other_step = s["predictor"] == "varying_inertia" and abs(step - THESIS_STEP) > 1e-12
        at = f" (its Δ = {THESIS_STEP:g} s; this run's {step:g} s)" if other_step else ""
        out.append(
            RunWarning(
                "prediction_error_beyond_thesis",
                f"{row}: max final error {worst:.4f} m exceeds the thesis' {bound:g} m for "
                f"{s['predictor']} prediction{at}: a stop may end that far from its prediction",
            )
        )
    return out


def format_warnings(warnings: list[dict]) -> list[str]:
    """The printed summary's lines, from the summary's `warnings` (dicts, as in JSON)."""
    return [f"  WARNING: {w['message']}" for w in warnings]
