"""Would a cheaper integrator of the simulated arm (the truth) be honest on the shipped scenarios?

    python benchmarks/truth_integrator.py [--scenarios sphere,sphere_constant,...] [--repeats 5]
        [--no-variants] [--json PATH]

Each scenario (as shipped; sphere_real with `predictor: {deadline: false}`, so its decisions do
not depend on the machine's load) and each stiff variant (VARIANTS: the truth's joint friction,
a payload) runs once with each candidate SimulatorConfig (CONFIGS) through
drake_brake.runner.run, and is compared with the tight reference (runge_kutta3, max_step 1e-4 s,
accuracy 1e-9): trigger, stop time, min true distance (summarize), the true distance at the
last tick both runs logged (`dfin`; the JSON also has summarize's final distances, whose runs
can end a tick apart), the largest |q − q_ref| and flange-position error over the ticks both
logged. Then, in one process, each config's diagram is built once and Simulator.AdvanceTo timed
(time.thread_time) `--repeats` times, interleaved across configs; the median, and the
integrator's counts (derivative evaluations, steps, step shrinkages from error control, smallest
adapted step) of the last run; `tiny`: steps shorter than 1e-9 s in one more, untimed run.
`stiff h·λ` is the near-rest stiffness of the truth's friction at t = 0: the largest eigenvalue
of M⁻¹·diag(viscous + coulomb/smoothing) times 1 ms (explicit Euler and RK2 are stable to 2, RK3
to 2.51 on the negative real axis).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.diagram import make_diagram
from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import make_simulator, run, summarize
from drake_brake.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "truth_integrator.json"
SCENARIOS = sorted(p.stem for p in (ROOT / "diagrams").glob("*.yaml"))
STEP = 0.001  # s, the control period: no step is longer

CONFIGS = {
    "rk3 err-ctrl": {
        "integration_scheme": "runge_kutta3",
        "max_step_size": STEP,
        "accuracy": 1e-6,
        "use_error_control": True,
    },
    "rk3 fixed": {
        "integration_scheme": "runge_kutta3",
        "max_step_size": STEP,
        "use_error_control": False,
    },
    "bs3": {"integration_scheme": "bogacki_shampine3", "max_step_size": STEP, "accuracy": 1e-6},
    "rk2 (default)": {"integration_scheme": "runge_kutta2", "max_step_size": STEP},
    "euler fixed": {"integration_scheme": "explicit_euler", "max_step_size": STEP},
}
REFERENCE = "reference"
REFERENCE_CONFIG = {
    "integration_scheme": "runge_kutta3",
    "max_step_size": 1e-4,
    "accuracy": 1e-9,
    "use_error_control": True,
}

# The campaign's friction (campaign/grid.py) with tests/test_runner.py's viscous terms: 1–5 N·m
# on the big joints, small distal ones; smoothing 0.05 rad/s as there, and 0.01 (the default).
COULOMB = [5, 5, 3, 3, 1, 0.5, 0.01]
VISCOUS = [1, 1, 0.5, 0.5, 0.1, 0.05, 0.001]
PAYLOAD = {"mass": 2.0, "com": [0.0, 0.0, 0.05], "inertia": [0.002, 0.002, 0.002]}
PAYLOAD_2KG = {"truth": {"payload": PAYLOAD}, "known": {"payload_mass": [0.0, 3.0]}}


def friction(smoothing: float) -> dict:
    return {"coulomb": COULOMB, "viscous": VISCOUS, "smoothing": smoothing}


VARIANTS = [
    # smoothing 0.05 and 0.01 as the campaign and the default; the smaller ones push the
    # friction's near-rest damping (h·λ) past explicit Euler's/RK2's limit 2, then RK3's 2.51.
    *(
        ("sphere", f"friction s={s:g}", {"truth": {"friction": friction(s)}})
        for s in (0.05, 0.01, 0.001, 0.0005, 0.0003, 0.0001)
    ),
    ("sphere", "payload 2 kg", PAYLOAD_2KG),
    (
        "sphere",
        "payload 2 kg + friction s=0.01",
        {**PAYLOAD_2KG, "truth": {"payload": PAYLOAD, "friction": friction(0.01)}},
    ),
    ("sphere_real", "friction s=0.01", {"truth": {"payload": PAYLOAD, "friction": friction(0.01)}}),
]


def scenario_for(name: str, extra: dict, sim: dict):
    """The scenario with `extra` and the simulator config merged on (JSON is YAML)."""
    override = {**extra, "simulator": sim}
    if name == "sphere_real":
        override["predictor"] = {"deadline": False}
    return load_scenario(name, override=json.dumps(override))


def stiffness(scenario) -> float:
    """h·λ_max of the friction's near-rest damping at motion.initial (0 without friction)."""
    f = scenario.truth.friction
    if not (f.coulomb or f.viscous):
        return 0.0
    diagram, h = make_diagram(scenario)
    context = h.plant.CreateDefaultContext()
    h.plant.SetPositions(context, np.asarray(scenario.motion.initial, dtype=float))
    m = h.plant.CalcMassMatrix(context)
    n = m.shape[0]
    c = np.asarray(f.coulomb or [0.0] * n) / f.smoothing
    d = np.diag(np.asarray(f.viscous or [0.0] * n) + c)
    return float(STEP * np.max(np.linalg.eigvals(np.linalg.solve(m, d)).real))


def accuracy_run(scenario) -> dict:
    """One run's figures and logs (q, ee at the ticks)."""
    r = run(scenario)
    s = summarize(r)
    keys = ("trigger_time_s", "stop_time_s", "min_distance_m", "final_distance_m", "collided")
    return {**{k: s[k] for k in keys}, "t": r.t, "q": r.q, "ee": r.ee, "d": r.distance}


def _diff(a, b) -> float | None:
    return None if a is None or b is None else float(a - b)


def compare(run_: dict, ref: dict) -> dict:
    """Errors against the reference over the ticks both logged (1 ms grid; runs end at rest)."""
    ka = np.round(run_["t"] / STEP).astype(np.int64)
    kb = np.round(ref["t"] / STEP).astype(np.int64)
    _, ia, ib = np.intersect1d(ka, kb, return_indices=True)
    dq = np.abs(run_["q"][ia] - ref["q"][ib])
    dee = np.linalg.norm(run_["ee"][ia] - ref["ee"][ib], axis=1)
    return {
        "trigger_dt_s": _diff(run_["trigger_time_s"], ref["trigger_time_s"]),
        "stop_dt_s": _diff(run_["stop_time_s"], ref["stop_time_s"]),
        "min_distance_err_m": _diff(run_["min_distance_m"], ref["min_distance_m"]),
        "final_distance_err_m": _diff(run_["final_distance_m"], ref["final_distance_m"]),
        # At the last tick both logged: the runs can end a tick apart (the reference's last
        # step ends just before the tick), and sphere_real's held arm still dithers.
        "last_common_distance_err_m": float(run_["d"][ia[-1]] - ref["d"][ib[-1]]),
        "end_dt_s": float(run_["t"][-1] - ref["t"][-1]),
        "max_q_err_rad": float(dq.max()),
        "max_ee_err_m": float(dee.max()),
        "ticks_compared": int(len(ia)),
    }


def integrator_counts(simulator) -> dict:
    i = simulator.get_integrator()
    smallest = float(i.get_smallest_adapted_step_size_taken())  # NaN: never adapted
    return {
        "derivative_evaluations": int(i.get_num_derivative_evaluations()),
        "steps": int(i.get_num_steps_taken()),
        "shrinkages_error_control": int(i.get_num_step_shrinkages_from_error_control()),
        "substep_failures": int(i.get_num_substep_failures()),
        "smallest_adapted_step_s": smallest if np.isfinite(smallest) else None,
        "largest_step_s": float(i.get_largest_step_size_taken()),
    }


def sliver_steps(diagram, h, scenario) -> int:
    """Steps shorter than 1e-9 s in one untimed run: an error-controlled step that lands an ulp
    short of the next tick is followed by one of ~2e-16 s (its derivative evaluations wasted)."""
    simulator = make_simulator(diagram, h, scenario)
    inner, last, count = simulator.get_monitor(), [-1.0], [0]  # -1: the call at t = 0

    def monitor(context):
        t = context.get_time()
        count[0] += t - last[0] < 1e-9
        last[0] = t
        return inner(context)

    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    return count[0]


def timed(scenarios: dict, repeats: int) -> dict:
    """{config: thread-time median of AdvanceTo, counts, simulated s}: each config's diagram
    built once, a fresh Simulator per run (as runner.run), runs interleaved across configs."""
    built = {k: (s, *make_diagram(s)) for k, s in scenarios.items()}
    times = {k: [] for k in scenarios}
    out = {}
    for _ in range(repeats):
        for k, (scenario, diagram, h) in built.items():  # the same order each round
            simulator = make_simulator(diagram, h, scenario)
            simulator.Initialize()
            start = time.thread_time()
            simulator.AdvanceTo(scenario.duration)
            times[k].append(time.thread_time() - start)
            plant_context = h.plant.GetMyContextFromRoot(simulator.get_context())
            out[k] = {
                **integrator_counts(simulator),
                "simulated_s": float(simulator.get_context().get_time()),
                "final_q": h.plant.GetPositions(plant_context).copy(),
            }
    for k, (scenario, diagram, h) in built.items():
        out[k]["sliver_steps"] = sliver_steps(diagram, h, scenario)
    for k in out:
        out[k]["thread_s_median"] = statistics.median(times[k])
        out[k]["thread_s_all"] = times[k]
    return out


def measure(name: str, label: str, extra: dict, repeats: int) -> list[dict]:
    """Rows of one scenario variant: every config against the reference."""
    configs = {**CONFIGS, REFERENCE: REFERENCE_CONFIG}
    scenarios = {k: scenario_for(name, extra, c) for k, c in configs.items()}
    runs = {k: accuracy_run(s) for k, s in scenarios.items()}
    stiff = stiffness(scenarios[REFERENCE])
    timing = timed({k: scenarios[k] for k in CONFIGS}, repeats)  # the reference: not a candidate
    rows = []
    for k, r in runs.items():
        row = {"scenario": name, "variant": label, "config": k, "simulator": configs[k]}
        row["stiffness_h_lambda"] = stiff
        row.update({f: r[f] for f in ("trigger_time_s", "stop_time_s", "collided")})
        row.update({f: r[f] for f in ("min_distance_m", "final_distance_m")})
        row.update(compare(r, runs[REFERENCE]))
        if k in timing:
            t = timing.pop(k)
            row["repeat_final_q_dev_rad"] = float(np.max(np.abs(t.pop("final_q") - r["q"][-1])))
            row.update(t)
            row["rtf_thread"] = t["simulated_s"] / t["thread_s_median"]
        rows.append(row)
    return rows


def _f(x, scale=1.0, fmt="{:9.2g}") -> str:
    return f"{'—':>9s}" if x is None else fmt.format(scale * x)


HEADER = (
    f"{'scenario':15s} {'variant':30s} {'config':13s} {'h·λ':>5s} {'trig Δms':>9s} "
    f"{'stop Δms':>9s} {'dmin Δm':>9s} {'dfin Δm':>9s} {'|Δq|rad':>9s} {'|Δee|m':>9s} "
    f"{'thread s':>8s} {'RTF':>5s} {'derivs':>6s} {'steps':>5s} {'tiny':>5s} {'shrink':>6s} "
    f"{'min h':>9s}"
)


def print_row(r: dict) -> None:
    if r["config"] == REFERENCE:  # its own figures, not errors
        print(
            f"{r['scenario']:15s} {r['variant']:30s} {r['config']:13s} "
            f"{r['stiffness_h_lambda']:5.2f}  trigger {_f(r['trigger_time_s'], 1, '{:.3f}')} s,"
            f" stop {_f(r['stop_time_s'], 1, '{:.3f}')} s, min d "
            f"{_f(r['min_distance_m'], 1, '{:.6f}')} m, final d "
            f"{_f(r['final_distance_m'], 1, '{:.6f}')} m, collided {r['collided']}"
        )
        return
    timing = ""
    if "thread_s_median" in r:
        timing = (
            f"{r['thread_s_median']:8.3f} {r['rtf_thread']:5.2f} {r['derivative_evaluations']:6d} "
            f"{r['steps']:5d} {r['sliver_steps']:5d} {r['shrinkages_error_control']:6d} "
            f"{_f(r['smallest_adapted_step_s'])}"
        )
    print(
        f"{r['scenario']:15s} {r['variant']:30s} {r['config']:13s} "
        f"{r['stiffness_h_lambda']:5.2f} {_f(r['trigger_dt_s'], 1e3)} {_f(r['stop_dt_s'], 1e3)} "
        f"{_f(r['min_distance_err_m'])} {_f(r['last_common_distance_err_m'])} "
        f"{_f(r['max_q_err_rad'])} {_f(r['max_ee_err_m'])} {timing}",
        flush=True,
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default=",".join(SCENARIOS))
    p.add_argument("--repeats", type=int, default=5, help="timed runs per config (median)")
    p.add_argument("--no-variants", action="store_true", help="only the shipped scenarios")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args(argv)
    names = [n for n in args.scenarios.split(",") if n]
    try:
        for name in names:
            load_scenario(name)
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    cases = [(n, "as shipped", {}) for n in names]
    if not args.no_variants:
        cases += [v for v in VARIANTS if v[0] in names]
    print(HEADER)
    rows = []
    for name, label, extra in cases:
        for row in measure(name, label, extra, args.repeats):
            print_row(row)
            rows.append(row)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, {"repeats": args.repeats, "rows": rows})
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
