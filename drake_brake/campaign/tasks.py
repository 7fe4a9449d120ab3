"""What a worker runs: plain strings in, plain dicts out (Drake objects do not pickle, so every
diagram is built in the worker). Each task is fail-soft: a run that raises returns a record
with its error text, and the campaign goes on."""

from __future__ import annotations

import logging
import time
import traceback

from drake_brake.campaign.generate import Generated, GeneratorParams, generate_text
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

# The summary's figures a campaign keeps per run (runner.summarize).
SUMMARY_FIELDS = (
    "braked",
    "collided",
    "min_distance_m",
    "final_distance_m",
    "threshold_m",
    "trigger_time_s",
    "stop_time_s",
    "braking_duration_s",
    "hold_time_s",
    "initial_distance_m",
    "starts_in_collision",
    "starts_within_threshold",
    "peak_joint_velocity_ratio",
    "latency_bound_exceeded",
    "payload_bound_exceeded",
    "mass_scale_bound_exceeded",
    "safety_failures",
    "baseline_prediction",
    "guarantee",
    "approach_per_tick_m",
    "distance_approach_per_tick_m",
    "guarantee_margin_m",
    "warnings",
    "wall_time_s",
)


def _quiet() -> None:
    # Drake warns once per plane obstacle (half-spaces and deformable contact): noise in a
    # campaign's output, of nothing a campaign uses.
    logging.getLogger("drake").setLevel(logging.ERROR)
    # A baseline pairing is warned once when the campaign checks its grid, and is in each of
    # its runs' rows (warnings): not again from every worker's run.
    logging.getLogger("drake_brake.warnings").setLevel(logging.ERROR)


def _minus(x, eps):
    return None if x is None else x - eps


def run_task(scenario_text: str, override: str) -> dict:
    """One run: the scenario text with the override merged on top, simulated; its record
    (SUMMARY_FIELDS, final and min distance − ε, or `error` if it raised)."""
    _quiet()
    start = time.perf_counter()
    record: dict = {"error": None}
    try:
        scenario = load_scenario(text=scenario_text, override=override)
        summary = run(scenario).summary
        record.update({k: summary.get(k) for k in SUMMARY_FIELDS})
        record["final_minus_epsilon_m"] = _minus(summary["final_distance_m"], scenario.threshold)
        record["min_minus_epsilon_m"] = _minus(summary["min_distance_m"], scenario.threshold)
    except (Exception, SystemExit) as e:  # noqa: BLE001 — fail-soft per run, reported
        tail = traceback.format_exception_only(type(e), e)[-1].strip()
        record = {"error": tail}
    record["task_wall_time_s"] = time.perf_counter() - start
    return record


def generate_task(template_text: str, index: int, params: GeneratorParams) -> Generated:
    """Scenario `index` of the campaign (generate.generate), fail-soft."""
    _quiet()
    try:
        return generate_text(template_text, index, params)
    except (Exception, SystemExit) as e:  # noqa: BLE001 — fail-soft, reported as dropped
        tail = traceback.format_exception_only(type(e), e)[-1].strip()
        return Generated(index=index, text=None, drawn=1, dropped={f"error: {tail}": 1})
