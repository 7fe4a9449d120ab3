"""A run's summary: its figures, JSON-ready (summarize), and as text (format_summary)."""

from __future__ import annotations

import math

import numpy as np

from drake_brake.guarantee import format_guarantee, guarantee_summary
from drake_brake.scenario import Scenario
from drake_brake.separation import format_separation
from drake_brake.warnings import baseline_pairing, format_warnings, from_summary

_GRAVITY_KEYS = (
    "braking_gravity_ratio",
    "braking_gravity_joint",
    "effort_gravity_ratio",
    "effort_gravity_joint",
)


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def summarize(r) -> dict:
    """The run's figures, JSON-ready (None where a figure does not exist)."""
    s = r.scenario
    # With no obstacle (braking disabled) every distance is +inf: reported as None.
    k = int(np.argmin(r.distance))
    simulated = float(r.t[-1]) if len(r.t) else 0.0
    summary = {
        "scenario": s.name,
        "controller": s.braking.controller,
        "smoothing": s.braking.smoothing,
        "predictor": s.predictor.name,
        "predictor_step_s": s.predictor.step,
        "threshold_m": s.threshold,
        "braking_enabled": s.braking_enabled,
        "braked": r.trigger_time is not None,
        "trigger_time_s": _num(r.trigger_time),
        "stop_time_s": _num(r.stop_time),
        "braking_duration_s": (
            _num(r.stop_time - r.trigger_time) if r.stop_time is not None else None
        ),
        "hold_time_s": _num(r.hold_time),
        "predicted_distance_at_trigger_m": None,
        "min_distance_m": _num(float(r.distance[k])),
        "min_distance_time_s": float(r.t[k]),
        "final_distance_m": _num(float(r.distance[-1])),
        "collided": bool(r.distance[k] < 0.0),
        **_start_summary(r),
        # The heaviest declared arm's |g_i| / (limit_scale·τ_max,i) at the run's poses, and
        # against τ_max (> 1: nothing holds it there), with their joints (GravityCheck).
        **(r.gravity.summary() if r.gravity is not None else dict.fromkeys(_GRAVITY_KEYS)),
        "unmonitored_bodies": list(r.unmonitored_bodies),
        "final_ee_m": [float(c) for c in r.ee[-1]],
        "peak_joint_velocity_ratio": float(np.max(np.abs(r.v) / r.velocity_limit)),
        "peak_joint_velocity_ratio_braking": _peak_after(r, r.trigger_time),
        "simulated_time_s": simulated,
        "wall_time_s": r.wall_time,
        "real_time_factor": simulated / r.wall_time if r.wall_time > 0 else None,
        **_compute_summary(r),
        "recording": None,
        "trajectory": None,  # the trajectory log's path (trajectory.py), set by the command
        # Bytes of the self-contained HTML recording (None without one).
        "recording_bytes": len(r.recording_html.encode()) if r.recording_html else None,
        **_io_summary(s),
    }
    summary.update(_drift_after_rest(r))
    summary.update(_drift_after_hold(r))
    summary.update(r.separation)
    summary["safety_failures"] = dict(r.safety_failures)
    summary["audit"] = r.audit
    summary["detection"] = r.detection
    if r.trigger_time is not None and np.any(r.fired > 0.5):
        i = int(np.argmax(r.fired > 0.5))  # the d̂ that fired the trigger
        summary["predicted_distance_at_trigger_m"] = _num(float(r.predicted_distance[i]))
    summary.update(
        guarantee_summary(
            s, r.t, r.distance, r.trigger_time, r.approach_per_tick, r.distance_approach_per_tick
        )
    )
    summary["warnings"] = [w.as_dict() for w in from_summary(summary)]
    return summary


def _start_summary(r) -> dict:
    """The true distance at t = 0: a scenario that starts in collision, or within ε (the
    trigger fires at once), tests nothing of the prediction (warned in the summary)."""
    d = r.distance
    return {
        "initial_distance_m": _num(float(d[0])) if len(d) else None,
        "starts_in_collision": bool(len(d) and d[0] < 0.0),
        "starts_within_threshold": bool(len(d) and d[0] <= r.scenario.threshold),
    }


def _compute_summary(r) -> dict:
    """The predictions' wall-clock cost, and how many ticks overran the control period."""
    s = r.scenario
    compute = r.compute_time[np.isfinite(r.compute_time)]
    return {
        "prediction_compute_ms_median": (float(np.median(compute) * 1e3) if compute.size else None),
        "prediction_compute_ms_p99": (
            float(np.percentile(compute, 99) * 1e3) if compute.size else None
        ),
        # Ticks whose prediction alone took longer than the control period (on a real-time
        # controller these would have missed their deadline).
        "prediction_overruns": int(np.count_nonzero(compute > s.control_period)),
        "prediction_ticks": int(compute.size),
        # Whether an overrun acts on the trigger (predictor.deadline), rather than only being
        # counted, and how (predictor.overrun; None without the deadline).
        "deadline_enforced": s.predictor.deadline,
        "overrun_mode": s.predictor.overrun if s.predictor.deadline else None,
        # Ticks whose prediction and d̂ together overran the period (wall clock), and of those
        # the ones over it in the thread's CPU time too (the rest: the machine's stalls).
        "tick_overruns": r.tick_overruns,
        "tick_overruns_cpu": r.tick_overruns_cpu,
        "kernels": r.kernels,
        **_overrun_stop(r),
    }


def _overrun_stop(r) -> dict:
    """With the deadline: the ticks that held the previous d̂, and whether the stop was an
    overrun's (the firing tick had missed the deadline) and a false one (its own prediction,
    computed but not used, gave d̂ > ε: on time, it would not have fired)."""
    deadline = r.scenario.predictor.deadline
    stopped = bool(deadline and r.trigger_time is not None and r.fired_on_overrun)
    own = r.own_distance_at_fire if stopped else math.nan
    return {
        "held_ticks": r.held_ticks if deadline else 0,
        "max_held_ticks": (
            r.scenario.predictor.max_held_ticks
            if deadline and r.scenario.predictor.overrun == "hold"
            else None
        ),
        "stopped_by_overrun": stopped,
        "false_stop_by_overrun": bool(stopped and own > r.scenario.threshold),
        "own_distance_at_trigger_m": _num(own),
    }


def _peak_after(r, t0: float | None) -> float | None:
    """Largest |q̇_i|/q̇_max,i from t0 on (None without t0)."""
    if t0 is None:
        return None
    after = r.t >= t0
    return float(np.max(np.abs(r.v[after]) / r.velocity_limit)) if np.any(after) else None


def _io_summary(s: Scenario) -> dict:
    """The sensing and actuation that were active, and whether the latency stayed within what the
    safety layer was told of (and compensates): beyond it, the run shows what happens, nothing
    the safety layer vouches for."""
    sensing, actuation = s.sensing, s.actuation
    exceeded = sensing.latency_ticks > sensing.assumed() or (
        actuation.latency_ticks > actuation.assumed()
    )
    return {
        "sensing": {
            "latency_ticks": sensing.latency_ticks,
            "assumed_latency_ticks": sensing.assumed(),
            "position_resolution_rad": sensing.position_resolution,
            "position_noise_rad": sensing.position_noise,
            "velocity_noise_rad_s": sensing.velocity_noise,
            "seed": sensing.seed,
            # Whether the safety layer filtered the measurement (sensing.filter, StateEstimator).
            "filtered": sensing.filtered(),
        },
        "actuation": {
            "latency_ticks": actuation.latency_ticks,
            "assumed_latency_ticks": actuation.assumed(),
        },
        "latency_ticks": s.latency_ticks(),
        "assumed_latency_ticks": s.assumed_latency_ticks(),
        # True latency (measurement or actuation) longer than the safety layer compensates.
        "latency_bound_exceeded": bool(exceeded),
        # The true payload outside the range the safety layer is told of (known.payload_mass).
        "payload_mass_kg": s.truth.payload.mass,
        "known_payload_mass_kg": list(s.known.payload_mass),
        # A pairing that does not carry the ε guarantee (guarantee.py): a baseline.
        "baseline_prediction": s.braking_enabled
        and baseline_pairing(s.braking.controller, s.predictor.name, s.braking.smoothing)
        is not None,
        "payload_bound_exceeded": not (
            s.known.payload_mass[0] <= s.truth.payload.mass <= s.known.payload_mass[1]
        ),
        "mass_scale": s.truth.mass_scale,
        "known_mass_scale": list(s.known.mass_scale),
        "mass_scale_bound_exceeded": not (
            s.known.mass_scale[0] <= s.truth.mass_scale <= s.known.mass_scale[1]
        ),
        # The simulated arm another model file than the safety layer's (truth.model): no
        # declared bound covers that.
        "model_bound_exceeded": bool(s.truth.model) and s.truth.model != s.robot.model,
    }


def _drift_after_rest(r) -> dict:
    """How far the arm moved after it came to rest (stop_time; without one, from the hold's
    latch: with sensor noise the held arm jitters above rest_velocity) until the end of the
    run: the largest end-effector displacement from the rest pose (m) and the largest joint
    displacement (rad); None without either. A stop that holds keeps both near zero."""
    rest = r.stop_time if r.stop_time is not None else r.hold_time
    if rest is None:
        return {"drift_after_rest_m": None, "drift_after_rest_rad": None}
    k = int(np.searchsorted(r.t, rest))
    ee, q = r.ee[k:] - r.ee[k], r.q[k:] - r.q[k]
    return {
        "drift_after_rest_m": float(np.max(np.linalg.norm(ee, axis=1))),
        "drift_after_rest_rad": float(np.max(np.abs(q))),
    }


def _drift_after_hold(r) -> dict:
    """How far the true arm moved from where it was when the hold latched (hold_time) until
    the end of the run: the largest end-effector displacement (m) and joint displacement (rad);
    None without a latch. Everything the hold let through counts, the motion it had to stop
    at the latch included (drift_after_rest starts later, at the first tick at rest)."""
    if r.hold_time is None:
        return {"drift_after_hold_m": None, "drift_after_hold_rad": None}
    k = int(np.searchsorted(r.t, r.hold_time - 1e-9))
    ee, q = r.ee[k:] - r.ee[k], r.q[k:] - r.q[k]
    return {
        "drift_after_hold_m": float(np.max(np.linalg.norm(ee, axis=1))),
        "drift_after_hold_rad": float(np.max(np.abs(q))),
    }


def _deadline_text(summary: dict) -> str:
    if not summary.get("deadline_enforced"):
        return ""
    if summary.get("overrun_mode") == "hold":
        text = (
            f" (deadline enforced: an overrun holds the previous d̂, lowered, for at most "
            f"{summary.get('max_held_ticks', 1)} tick(s), {summary.get('held_ticks', 0)} held"
        )
    else:
        text = " (deadline enforced: an overrun fires the trigger"
    if summary.get("stopped_by_overrun"):
        own = summary.get("own_distance_at_trigger_m")
        own_text = "—" if own is None else f"{own:.4f} m"
        text += "; this stop was an overrun's, " + (
            f"a false stop: its own d̂ {own_text} > ε"
            if summary.get("false_stop_by_overrun")
            else f"its own d̂ {own_text} would have fired too"
        )
    return text + ")"


def _detection_lines(detection: dict | None) -> list[str]:
    if not detection:
        return []
    when = f"at {detection['time_s']:.3f} s" if detection["alarm"] else "never"
    peak = detection["peak_ratio"]
    peak = "—" if peak is None else f"{peak:.2f} of its threshold (joint {detection['peak_joint']})"
    return [f"  collision detection: alarm {when}; largest residual {peak}"]


def _audit_lines(audit: dict | None) -> list[str]:
    if not audit:
        return []
    return [
        f"  audit: the reference d̂ beside the trigger's at {audit['ticks']} ticks: decisions "
        f"differ at {audit['decisions_differ']}, values at {audit['values_differ']} (largest "
        f"difference within ε + margin {audit['max_difference_m']:.2e} m)"
        + (f"; first: {audit['first']}" if audit["first"] else "")
    ]


def format_summary(summary: dict) -> str:
    def f(key, unit="", fmt="{:.4f}"):
        value = summary.get(key)
        return "—" if value is None else (fmt.format(value) + unit)

    lines = [
        f"scenario {summary['scenario']}: {summary['controller']} braking "
        f"({summary['smoothing']}), {summary['predictor']} prediction, ε = "
        f"{summary['threshold_m']:.3f} m",
        f"  braked: {summary['braked']}  trigger at {f('trigger_time_s', ' s')}, at rest at "
        f"{f('stop_time_s', ' s')} (braking {f('braking_duration_s', ' s')}), holding from "
        f"{f('hold_time_s', ' s', '{:.3f}')}",
        f"  distance robot–obstacle: min {f('min_distance_m', ' m')} at "
        f"{f('min_distance_time_s', ' s', '{:.3f}')}, final {f('final_distance_m', ' m')}, "
        f"collided: {summary['collided']}",
        f"  drift after rest: {f('drift_after_rest_m', ' m', '{:.2e}')} at the end effector, "
        f"{f('drift_after_rest_rad', ' rad', '{:.2e}')} at the joints; after the hold latched: "
        f"{f('drift_after_hold_m', ' m', '{:.2e}')}, {f('drift_after_hold_rad', ' rad', '{:.2e}')}",
        f"  simulated {f('simulated_time_s', ' s', '{:.3f}')} in {f('wall_time_s', ' s', '{:.2f}')}"
        f" (real-time factor {f('real_time_factor', '', '{:.3f}')}); prediction "
        f"{f('prediction_compute_ms_median', ' ms', '{:.3f}')} median, "
        f"{f('prediction_compute_ms_p99', ' ms', '{:.3f}')} p99, "
        f"{summary['prediction_overruns']} of {summary['prediction_ticks']} ticks over the period"
        f" ({summary['tick_overruns']} with d̂, {summary['tick_overruns_cpu']} of them in CPU "
        "time)" + _deadline_text(summary),
    ]
    lines.extend(format_guarantee(summary))
    kernels = summary.get("kernels")
    if kernels:
        lines.append(
            f"  kernels: prediction {kernels['predictor']}, braking torque "
            f"{kernels['braking_controller']}"
        )
    if summary.get("unmonitored_bodies"):
        lines.append(
            f"  not measured: {', '.join(summary['unmonitored_bodies'])} (left out of "
            "robot.monitored_bodies, or welded to the world: a fixed base cannot brake away)"
        )
    sensing, actuation = summary.get("sensing"), summary.get("actuation")
    if sensing is not None and actuation is not None:
        lines.append(
            f"  sensing: latency {sensing['latency_ticks']} ticks (compensated "
            f"{sensing['assumed_latency_ticks']}), resolution "
            f"{sensing['position_resolution_rad']:g} rad, noise σ_q "
            f"{sensing['position_noise_rad']:g} rad, σ_v {sensing['velocity_noise_rad_s']:g} "
            f"rad/s (seed {sensing['seed']}{', filtered' if sensing.get('filtered') else ''}); "
            f"actuation: latency {actuation['latency_ticks']} "
            f"ticks (compensated {actuation['assumed_latency_ticks']})"
        )
    lines.extend(_audit_lines(summary.get("audit")))
    lines.extend(_detection_lines(summary.get("detection")))
    lines.extend(format_separation(summary))
    lines.extend(format_warnings(summary.get("warnings", [])))
    if summary.get("recording"):
        size = summary.get("recording_bytes")
        size = f" ({size / 1e6:.1f} MB)" if size else ""
        lines.append(f"  recording: {summary['recording']}{size}")
    return "\n".join(lines)
