"""`drake-brake simulate`: run a scenario, print its summary, write plots and a Meshcat recording.

    drake-brake simulate [SCENARIO] [--scenario-text OVERRIDE] [--json PATH] [--out DIR]
                         [--meshcat] [--sweep-threshold EPS,EPS,...]

SCENARIO is a YAML file or the name of one in diagrams/ (default: sphere). Everything is validated
before anything is written; outputs are written to a temporary folder and moved into --out at the
end, so bad input leaves no files behind.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import EventStatus

from drake_brake.cli import check_writable
from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.scenario import Scenario, load_scenario, scenario_to_yaml

RECORDING_FILE = "recording.html"


@dataclasses.dataclass
class RunResult:
    """One run: the logs at the control ticks, and its summary."""

    scenario: Scenario
    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, n) rad
    v: np.ndarray  # (N, n) rad/s
    tau: np.ndarray  # (N, n) N·m, the torque sent to the plant
    ee: np.ndarray  # (N, 3) m, end-effector path in world
    distance: np.ndarray  # (N,) m, true signed distance obstacles – robot (monitored bodies)
    predicted_t: np.ndarray  # (M,) s, when each d̂ was computed
    predicted_distance: np.ndarray  # (M,) m, the trigger's d̂ (NaN where it failed)
    fired: np.ndarray  # (M,) 0/1
    compute_time: np.ndarray  # (M,) s, wall time of each prediction (NaN: not measured)
    trigger_time: float | None  # s, when the trigger fired
    stop_time: float | None  # s, first tick at rest after the trigger
    wall_time: float  # s, spent in Simulator.AdvanceTo
    velocity_limit: np.ndarray  # (n,) rad/s
    effort_limit: np.ndarray  # (n,) N·m
    recording_html: str | None = None
    summary: dict = dataclasses.field(default_factory=dict)


def _log(logger, context) -> tuple[np.ndarray, np.ndarray]:
    log = logger.FindLog(context)
    return np.asarray(log.sample_times()).copy(), np.asarray(log.data()).T.copy()


def run(
    scenario: Scenario, *, meshcat: Meshcat | None = None, realtime_rate: float = 0.0
) -> RunResult:
    """Simulates `scenario`; with `meshcat`, shows it there and keeps a recording of it.

    realtime_rate > 0 paces the simulation (1.0: wall clock) for a person watching live.
    """
    if not (math.isfinite(realtime_rate) and realtime_rate >= 0.0):
        raise DrakeBrakeError(f"realtime_rate must be ≥ 0, got {realtime_rate}")
    diagram, h = make_diagram(scenario, meshcat=meshcat)
    plant, n = h.plant, h.plant.num_positions()
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    ResetIntegratorFromFlags(simulator, "runge_kutta3", scenario.control_period)
    simulator.get_mutable_integrator().set_target_accuracy(scenario.accuracy)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, np.asarray(scenario.motion.initial, dtype=float))
    plant.SetVelocities(plant_context, np.zeros(n))

    # A braked run ends `settle` s after the arm first comes to rest.
    rest_since = [None]
    if h.trigger is not None:
        fired_port = h.trigger.GetOutputPort("fired")
        trigger_context = h.trigger.GetMyContextFromRoot(context)

        def monitor(root_context):
            if not fired_port.Eval(trigger_context)[0] > 0.5:
                return EventStatus.DidNothing()
            resting = np.all(np.abs(plant.GetVelocities(plant_context)) <= scenario.rest_velocity)
            t = root_context.get_time()
            if rest_since[0] is None and resting:
                rest_since[0] = t
            if rest_since[0] is not None and t - rest_since[0] >= scenario.settle:
                return EventStatus.ReachedTermination(diagram, "at rest after braking")
            return EventStatus.DidNothing()

        simulator.set_monitor(monitor)

    if meshcat is not None:
        view = scenario.visualization
        meshcat.SetCameraPose(np.asarray(view.camera, float), np.asarray(view.target, float))
    simulator.Initialize()
    if h.visualizer is not None:
        h.visualizer.StartRecording(set_transforms_while_recording=True)
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration)
    wall_time = time.perf_counter() - start
    recording_html = None
    if h.visualizer is not None:
        h.visualizer.StopRecording()
        h.visualizer.PublishRecording()
        recording_html = meshcat.StaticHtml()

    t, x = _log(h.loggers["state"], context)
    _, tau = _log(h.loggers["actuation"], context)
    m = min(len(t), len(tau))
    t, x, tau = t[:m], x[:m], tau[:m]
    q, v = x[:, :n], x[:, n:]
    if "predicted_distance" in h.loggers:
        logged_t, d_hat = _log(h.loggers["predicted_distance"], context)
        _, fired = _log(h.loggers["fired"], context)
        d_hat, fired = d_hat[:, 0], fired[:, 0]
        # A logger samples at t_k before the updates at t_k: its sample at t_k holds what the
        # trigger computed at t_k−1. Timed by when it was computed:
        predicted_t = np.maximum(logged_t - scenario.control_period, 0.0)
    else:
        predicted_t, d_hat, fired = np.zeros(0), np.zeros(0), np.zeros(0)
    if "compute_time" in h.loggers:
        _, compute_time = _log(h.loggers["compute_time"], context)
        compute_time = compute_time[:, 0]
    else:
        compute_time = np.zeros(0)

    trigger_time = None
    if h.trigger is not None:
        value = float(h.trigger.GetOutputPort("time_fired").Eval(trigger_context)[0])
        trigger_time = value if math.isfinite(value) else None
    stop_time = None
    if trigger_time is not None:
        resting = np.all(np.abs(v) <= scenario.rest_velocity, axis=1) & (t >= trigger_time)
        if np.any(resting):
            stop_time = float(t[np.argmax(resting)])

    result = RunResult(
        scenario=scenario,
        t=t,
        q=q,
        v=v,
        tau=tau,
        ee=h.robot.ee_positions(q),
        distance=h.clearance.distances_along(q),
        predicted_t=predicted_t,
        predicted_distance=d_hat,
        fired=fired,
        compute_time=compute_time,
        trigger_time=trigger_time,
        stop_time=stop_time,
        wall_time=wall_time,
        velocity_limit=h.robot.limits.velocity,
        effort_limit=h.robot.limits.effort,
        recording_html=recording_html,
    )
    result.summary = summarize(result)
    return result


def _num(x) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def summarize(r: RunResult) -> dict:
    """The run's figures, JSON-ready (None where a figure does not exist)."""
    s = r.scenario
    # With no obstacle (braking disabled) every distance is +inf: reported as None.
    k = int(np.argmin(r.distance))
    simulated = float(r.t[-1]) if len(r.t) else 0.0
    compute = r.compute_time[np.isfinite(r.compute_time)]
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
        "predicted_distance_at_trigger_m": None,
        "min_distance_m": _num(float(r.distance[k])),
        "min_distance_time_s": float(r.t[k]),
        "final_distance_m": _num(float(r.distance[-1])),
        "collided": bool(r.distance[k] < 0.0),
        "final_ee_m": [float(c) for c in r.ee[-1]],
        "peak_joint_velocity_ratio": float(np.max(np.abs(r.v) / r.velocity_limit)),
        "simulated_time_s": simulated,
        "wall_time_s": r.wall_time,
        "real_time_factor": simulated / r.wall_time if r.wall_time > 0 else None,
        "prediction_compute_ms_median": (float(np.median(compute) * 1e3) if compute.size else None),
        "prediction_compute_ms_p99": (
            float(np.percentile(compute, 99) * 1e3) if compute.size else None
        ),
        # Ticks whose prediction alone took longer than the control period (on a real-time
        # controller these would have missed their deadline).
        "prediction_overruns": int(np.count_nonzero(compute > s.control_period)),
        "prediction_ticks": int(compute.size),
        "recording": None,
    }
    if r.trigger_time is not None and np.any(r.fired > 0.5):
        i = int(np.argmax(r.fired > 0.5))  # the d̂ that fired the trigger
        summary["predicted_distance_at_trigger_m"] = _num(float(r.predicted_distance[i]))
    return summary


def format_summary(summary: dict) -> str:
    def f(key, unit="", fmt="{:.4f}"):
        value = summary.get(key)
        return "—" if value is None else (fmt.format(value) + unit)

    lines = [
        f"scenario {summary['scenario']}: {summary['controller']} braking "
        f"({summary['smoothing']}), {summary['predictor']} prediction, ε = "
        f"{summary['threshold_m']:.3f} m",
        f"  braked: {summary['braked']}  trigger at {f('trigger_time_s', ' s')}, at rest at "
        f"{f('stop_time_s', ' s')} (braking {f('braking_duration_s', ' s')})",
        f"  distance robot–obstacle: min {f('min_distance_m', ' m')} at "
        f"{f('min_distance_time_s', ' s', '{:.3f}')}, final {f('final_distance_m', ' m')}, "
        f"collided: {summary['collided']}",
        f"  simulated {f('simulated_time_s', ' s', '{:.3f}')} in {f('wall_time_s', ' s', '{:.2f}')}"
        f" (real-time factor {f('real_time_factor', '', '{:.3f}')}); prediction "
        f"{f('prediction_compute_ms_median', ' ms', '{:.3f}')} median, "
        f"{f('prediction_compute_ms_p99', ' ms', '{:.3f}')} p99, "
        f"{summary['prediction_overruns']} of {summary['prediction_ticks']} ticks over the period",
    ]
    if summary.get("recording"):
        lines.append(f"  recording: {summary['recording']}")
    return "\n".join(lines)


# --- command line --------------------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="drake-brake simulate",
        description="Run a scenario: summary, PNG plots and a Meshcat recording (HTML).",
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        help="scenario YAML file, or a name in diagrams/ (default: sphere)",
    )
    p.add_argument("--scenario-text", default="", help="YAML merged on top of the scenario")
    p.add_argument("--json", type=Path, default=None, help="write the summary as JSON here")
    p.add_argument("--out", type=Path, default=None, help="output folder (default out/<name>)")
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="serve the run live in Meshcat, print the URL and wait for Enter",
    )
    p.add_argument(
        "--sweep-threshold",
        default=None,
        metavar="EPS,...",
        help="run once per threshold ε (m), e.g. 0.05,0.10,0.15 (Table 6.3)",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    return p


class _ArgumentError(DrakeBrakeError):
    pass


def _parse_sweep(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise _ArgumentError(
            f"--sweep-threshold: expected comma-separated numbers ≥ 0 (m), got '{text}'"
        ) from None
    if not values or not all(math.isfinite(x) and x >= 0.0 for x in values):
        raise _ArgumentError(f"--sweep-threshold: every threshold ε must be ≥ 0 m, got '{text}'")
    return values


def _write_outputs(result: RunResult, folder: Path, *, plots: bool) -> dict:
    """Writes the recording, plots and summary of one run into folder (a fresh temp dir)."""
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    if result.recording_html is not None:
        (folder / RECORDING_FILE).write_text(result.recording_html)
        files["recording"] = RECORDING_FILE
    if plots:
        from drake_brake.plots import plot_run

        files["plots"] = [p.name for p in plot_run(result, folder)]
    (folder / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    return files


def _move_into(tmp: Path, out: Path) -> None:
    """Moves every file of tmp into out (created if needed), replacing same-named files."""
    out.mkdir(parents=True, exist_ok=True)
    for src in sorted(tmp.rglob("*")):
        if src.is_file():
            dst = out / src.relative_to(tmp)
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(src, dst)  # the temp folder may be on another file system


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of `drake-brake simulate`."""
    parser = _parser()
    args = parser.parse_args(argv)
    # Validate everything before writing anything.
    scenario = load_scenario(args.scenario, override=args.scenario_text)
    sweep = _parse_sweep(args.sweep_threshold)
    out = args.out if args.out is not None else Path("out") / scenario.name
    check_writable(out, "--out", folder=True)
    if args.json is not None:
        check_writable(args.json, "--json", folder=False)
    if sweep is not None:
        scenarios = [
            (f"eps_{eps:.3f}", dataclasses.replace(scenario, threshold=eps).validate())
            for eps in sweep
        ]
    else:
        scenarios = [("", scenario)]

    # Outputs go to a temp folder first; nothing appears under --out unless the runs succeed.
    tmp = Path(tempfile.mkdtemp(prefix=f"drake_brake_{scenario.name}_"))
    summaries = []
    try:
        for sub, sc in scenarios:
            meshcat = Meshcat()  # localhost only; it also renders the recording's HTML
            if args.meshcat:
                print(f"Meshcat: {meshcat.web_url()}  (open it to watch the run)", flush=True)
                if sys.stdin.isatty():  # a person is there: let them open the page first
                    _wait(f"Press Enter to start '{sc.name}' {sub}".rstrip())
            result = run(sc, meshcat=meshcat, realtime_rate=1.0 if args.meshcat else 0.0)
            files = _write_outputs(result, tmp / sub if sub else tmp, plots=not args.no_plots)
            summary = dict(result.summary)
            if "recording" in files:
                summary["recording"] = (
                    str(out / sub / files["recording"]) if sub else str(out / files["recording"])
                )
            summary["plots"] = [
                str(out / sub / name) if sub else str(out / name) for name in files.get("plots", [])
            ]
            print(format_summary(summary), flush=True)
            summaries.append(summary)
            if args.meshcat:
                _wait_for_viewer(meshcat)
            del meshcat
        document = summaries[0] if sweep is None else {"sweep": "threshold_m", "runs": summaries}
        if sweep is not None:
            print(format_sweep(summaries))
            if not args.no_plots:
                from drake_brake.plots import plot_sweep

                plot_sweep(summaries, tmp)
        (tmp / "summary.json").write_text(json.dumps(document, indent=2) + "\n")
        _move_into(tmp, out)
        if args.json is not None:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(document, indent=2) + "\n")
        print(f"outputs in {out}/")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


def format_sweep(summaries: list[dict]) -> str:
    lines = ["threshold ε [m]   final distance [m]   min distance [m]   braked   collided"]
    for s in summaries:
        lines.append(
            f"{s['threshold_m']:15.3f}   {s['final_distance_m']:18.4f}   "
            f"{s['min_distance_m']:16.4f}   {str(s['braked']):6s}   {s['collided']}"
        )
    return "\n".join(lines)


def _wait(prompt: str) -> None:
    """Waits for Enter (or Ctrl-C); returns at once when stdin is closed or not interactive."""
    print(prompt, flush=True)
    try:
        sys.stdin.readline()
    except KeyboardInterrupt:
        pass


def _wait_for_viewer(meshcat: Meshcat) -> None:
    _wait(f"The run is replayable at {meshcat.web_url()} (press Enter or Ctrl-C to go on)")


if __name__ == "__main__":
    from drake_brake.cli import guarded

    sys.exit(guarded(main)(None))
