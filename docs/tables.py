"""The renderers of docs/generate.py's tables: one function per benchmark result file
(benchmarks/results/NAME.json), registered under NAME, returning Markdown."""

from __future__ import annotations

from collections.abc import Callable

TABLES: dict[str, Callable[[dict], str]] = {}


def table(name: str):
    """Registers the renderer of benchmarks/results/NAME.json."""

    def register(render):
        TABLES[name] = render
        return render

    return register


def stamp_line(doc: dict) -> str:
    """What measured a result, where and when (benchmarks/stamp.py)."""
    s = doc.get("stamp")
    if not s:
        return "*Measured before results carried a stamp: commit and machine not recorded.*"
    machine = s.get("machine", {})
    commit = s.get("commit", "?")[:10] + (" with uncommitted changes" if s.get("dirty") else "")
    return (
        f"*Measured by `{s.get('command', '?')}` at commit {commit}, {s.get('date', '?')}, on "
        f"{machine.get('cpu', '?')} ({machine.get('cores', '?')} cores, load "
        f"{machine.get('load_average', '?')}).*"
    )


def markdown(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _mm(x) -> str:
    return "—" if x is None else f"{1e3 * x:+.2f}"


@table("guarantee_campaign")
def guarantee_campaign(doc: dict) -> str:
    """benchmarks/guarantee_campaign.py: per pairing, whether it carries the ε guarantee, and
    what the campaign measured of it."""
    rows = []
    for r in doc["rows"]:
        p = r.get("pairing")
        carried = "—" if p is None else ("**carried**" if p["carried"] else "baseline")
        warned = (r.get("warnings") or {}).get("baseline_pairing", 0)
        rows.append(
            [
                r["combination"],
                carried,
                r["runs"],
                r["collisions"],
                r["braked"],
                _mm(r["worst_final_minus_epsilon_m"]),
                _mm(r["worst_min_minus_epsilon_m"]),
                _mm(r["worst_guarantee_margin_m"]),
                r["guarantee_kept"],
                warned,
            ]
        )
    header = [
        "combination",
        "pairing",
        "runs",
        "collisions",
        "braked",
        "worst final − ε [mm]",
        "worst min − ε [mm]",
        "worst guarantee margin [mm]",
        "kept",
        "warned baseline",
    ]
    intro = (
        f"{doc['n']} scenarios asked (campaign {doc['campaign']}), {doc['confirmed']} confirmed "
        "colliding unguarded; the guarded rows are over the confirmed ones."
    )
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


def _num(x, fmt: str, scale: float = 1.0) -> str:
    return "—" if x is None else format(scale * x, fmt)


def _seconds(x, cap) -> str:
    return f"> {cap:g}" if x is None else f"{x:.3f}"


def _robots(doc: dict) -> list[tuple[str, object]]:
    """(robot model, its results) of a benchmark that runs one table per robot."""
    robots = doc.get("robots")
    if isinstance(robots, dict):
        return list(robots.items())
    if isinstance(robots, list):
        return [(r["robot"], r) for r in robots]
    return [(doc.get("robot", "?"), doc)]


@table("braking")
def braking(doc: dict) -> str:
    """benchmarks/braking.py: each law braking from random states at ± maximum velocity."""
    out = [
        f"{doc['states']} random states (seed {doc['seed']}), every joint at ± its maximum "
        f"velocity, braking torque ≤ {doc['limit_scale']:g}·τ_max."
    ]
    header = [
        "controller",
        "stop time median / max [s]",
        "EE stop distance median / max [m]",
        "max \\|τ\\|/τ_max",
        "max \\|q̇\\|/q̇_max",
        "chattering median / max",
        "not at rest",
    ]
    for robot, arm in _robots(doc):
        rows = []
        for r in arm["controllers"]:
            cap = r.get("max_time", "?")
            rows.append(
                [
                    f"{r['controller']} + {r['smoothing']}",
                    f"{_seconds(r['stop_time_median'], cap)} / {_seconds(r['stop_time_max'], cap)}",
                    f"{r['stop_distance_median']:.3f} / {r['stop_distance_max']:.3f}",
                    f"{r['torque_ratio_max']:.2f}",
                    f"{r['speed_ratio_max']:.2f}",
                    f"{r['chattering_median']:.0f} / {r['chattering_max']}",
                    r["not_at_rest"],
                ]
            )
        out += [f"**`{robot}`**", markdown(header, rows)]
    return "\n\n".join([*out, stamp_line(doc)]) + "\n"


@table("prediction")
def prediction(doc: dict) -> str:
    """benchmarks/prediction.py: each predictor's end-effector error against the braking
    simulation, and its compute time."""
    out = [
        f"{doc['states']} states (seed {doc['seed']}), Δ = {doc['step_s']} s, "
        f"{doc['repeats']} timed calls per state."
    ]
    header = [
        "controller",
        "predictor",
        "max / median final EE error [m]",
        "max path error [m]",
        "compute median / p99 [ms]",
    ]
    for robot, results in _robots(doc):
        rows = [
            [
                s["controller"],
                s.get("label", s["predictor"]),
                f"{_num(s['max_final_error_m'], '.2g')} / {_num(s['median_final_error_m'], '.2g')}",
                _num(s["max_path_error_m"], ".2g"),
                f"{_num(s['median_compute_ms'], '.3f')} / {_num(s['p99_compute_ms'], '.3f')}",
            ]
            for s in (results if isinstance(results, list) else results["results"])
        ]
        out += [f"**`{robot}`**", markdown(header, rows)]
    return "\n\n".join([*out, stamp_line(doc)]) + "\n"


@table("latency")
def latency(doc: dict) -> str:
    """benchmarks/latency.py: what a tick of the safety path costs on the shipped scenarios."""
    header = [
        "scenario",
        "predictor",
        "K",
        "S",
        "tick median / p99 / max [ms]",
        "over the period: timed, in runs (CPU)",
        "kernel model + distance [ms]",
        "overhead: tick, prediction",
        "real-time factor",
    ]
    rows = [
        [
            r["scenario"],
            r["predictor"],
            f"{r['model_evaluations_median']:.0f}",
            f"{r['distance_configurations_median']:.0f}",
            f"{r['tick_ms_median']:.3f} / {r['tick_ms_p99']:.3f} / {r['tick_ms_max']:.3f}",
            f"{r['overruns']} / {r['timed_ticks']}, {sum(r['run_overruns'])} "
            f"({sum(r['run_overruns_cpu'])}) / {sum(r['run_ticks'])}",
            f"{r['kernel_model_ms_median']:.3f} + {r['kernel_distance_ms_median']:.3f}",
            f"{r['overhead_median']:.2f}, {r['predict_overhead_median']:.2f}",
            f"{r['real_time_factor']:.2f}",
        ]
        for r in doc["rows"]
    ]
    intro = f"Clock: {doc.get('clock', 'wall')}."
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


@table("distances")
def distances(doc: dict) -> str:
    """benchmarks/distances.py: signed distances per shape pair against exact oracles."""
    header = [
        "robot shape",
        "obstacle",
        "pairs",
        "Drake largest over / under-estimate [m]",
        "coal largest over / under-estimate [m]",
    ]
    rows = []
    for r in doc["rows"]:
        drake = (
            "no distance"
            if r["drake_unsupported"]
            else f"{_num(r['drake_max_over_m'], '+.1e')} / {_num(r['drake_max_under_m'], '+.1e')}"
        )
        coal = f"{_num(r['coal_max_over_m'], '+.1e')} / {_num(r['coal_max_under_m'], '+.1e')}"
        rows.append([r["robot"], r["obstacle"], r["pairs"], drake, coal])
    intro = f"{doc['samples']} random poses per pair (seed {doc['seed']}); over: the unsafe side."
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


@table("imperfections")
def imperfections(doc: dict) -> str:
    """benchmarks/imperfections.py: each imperfection alone, on each scenario."""
    header = [
        "imperfection",
        "scenario",
        "braked",
        "collided",
        "final − ε [mm]",
        "min − ε [mm]",
        "drift after rest [mm]",
        "bound exceeded",
    ]
    rows = [
        [
            r["imperfection"],
            r["scenario"],
            r["braked"],
            "**yes**" if r["collided"] else "no",
            _mm(r["final_minus_epsilon_m"]),
            _mm(r["min_minus_epsilon_m"]),
            _num(r["drift_after_rest_m"], ".2f", 1e3),
            r["bound_exceeded"],
        ]
        for r in sorted(doc["rows"], key=lambda r: r["imperfection"])
    ]
    return f"{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


@table("truth_integrator")
def truth_integrator(doc: dict) -> str:
    """benchmarks/truth_integrator.py: cheaper integrators of the simulated arm against a fine
    error-controlled reference, worst over the shipped scenarios and over the stiff variants."""
    groups: dict[str, list[dict]] = {}
    for r in doc["rows"]:
        if r["config"] != "reference":
            groups.setdefault(_integrator(r), []).append(r)

    def worst(rows, key, scale=1.0):
        values = [abs(r[key]) for r in rows if r.get(key) is not None]
        return "—" if not values else f"{scale * max(values):.2g}"

    header = [
        "integrator (steps ≤ 1 ms)",
        "\\|q − q_ref\\| shipped / variants [rad]",
        "flange error shipped / variants [m]",
        "trigger, stop shift [ms]",
        "derivative evaluations, shipped",
    ]
    rows = []
    for config, rs in groups.items():
        shipped = [r for r in rs if r["variant"] == "as shipped"]
        variants = [r for r in rs if r["variant"] != "as shipped"]
        rows.append(
            [
                config,
                f"{worst(shipped, 'max_q_err_rad')} / {worst(variants, 'max_q_err_rad')}",
                f"{worst(shipped, 'max_ee_err_m')} / {worst(variants, 'max_ee_err_m')}",
                f"{worst(rs, 'trigger_dt_s', 1e3)}, {worst(rs, 'stop_dt_s', 1e3)}",
                sum(r.get("derivative_evaluations", 0) for r in shipped),
            ]
        )
    cases = sorted({(r["scenario"], r["variant"]) for r in doc["rows"]})
    shipped = ", ".join(f"`{s}`" for s, v in cases if v == "as shipped")
    n_variants = sum(1 for _, v in cases if v != "as shipped")
    intro = (
        f"The scenarios {shipped} as shipped and {n_variants} stiff variants "
        "(the truth's joint friction with smoothing down to 1e-4 rad/s, a 2 kg payload), each "
        "against RK3 at 0.1 ms with error control at 1e-9; worst over the ticks and the cases."
    )
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


def _integrator(row: dict) -> str:
    """An integrator's name from the settings the row ran with (labels change, settings not)."""
    s = row.get("simulator") or {}
    scheme = s.get("integration_scheme", row["config"])
    fixed_only = scheme in ("runge_kutta2", "explicit_euler")  # no error estimate
    if s.get("use_error_control", True) and not fixed_only:  # SimulatorConfig's default: on
        return f"{scheme}, error control {s.get('accuracy', '?'):g}"
    return f"{scheme}, fixed"


@table("kernel_terms")
def kernel_terms(doc: dict) -> str:
    """benchmarks/kernel_terms.py: one evaluation of M, C q̇ + D q̇, g three ways."""
    rows = [[name, f"{us:.2f}"] for name, us in doc["us_per_call"].items()]
    rows.append(["(the fastest njit loop)", f"{doc['njit_loop_fastest_us_per_call']:.2f}"])
    intro = f"`{doc['model']}`, {doc['n']} joints, median over {doc['calls']} calls."
    table_ = markdown(["rigid-body terms", "µs per call"], rows)
    return f"{intro}\n\n{table_}\n\n{stamp_line(doc)}\n"


@table("kernel_eigen")
def kernel_eigen(doc: dict) -> str:
    """benchmarks/kernel_eigen.py: the kernels' eigendecomposition and SPD solve of M against
    numba's LAPACK bindings."""
    rows = [[name, f"{m:.3f}", f"{f:.3f}"] for name, (m, f) in doc["rows"].items()]
    table_ = markdown(["call (n = 7)", "µs, median loop", "µs, fastest loop"], rows)
    return f"{doc['clock']} clock, {doc['calls']} calls a loop.\n\n{table_}\n\n{stamp_line(doc)}\n"


@table("kernel_predict")
def kernel_predict(doc: dict) -> str:
    """benchmarks/kernel_predict.py: one compiled prediction, this source against a baseline."""
    rows = []
    for name, r in doc["rows"].items():
        for loop in ("njit", "python"):
            old, new = r["old"][loop], r["new"][loop]
            rows.append([name, r["kernel"], loop, f"{old:.1f}", f"{new:.1f}", f"{old / new:.2f}"])
    header = ["scenario", "kernel", "called from", "baseline [µs]", "this source [µs]", "ratio"]
    intro = f"Baseline commit {doc['baseline'][:10]}, {doc['clock']} clock."
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"


@table("kernel_damping")
def kernel_damping(doc: dict) -> str:
    """benchmarks/kernel_damping.py: the joint-damping prediction in Python and compiled."""
    header = ["predictor", "compiled", "median / p99 [ms]", "joint-damping part [ms]", "rows"]
    rows = [
        [
            r["predictor"],
            r["compiled"],
            f"{r['median_ms']:.3f} / {r['p99_ms']:.3f}",
            f"{r['damping_median_ms']:.3f}",
            f"{r['rows_median']:.0f}",
        ]
        for r in doc["rows"]
    ]
    intro = f"`plane`'s arm and law, {doc['states']} states × {doc['repeats']} repeats."
    return f"{intro}\n\n{markdown(header, rows)}\n\n{stamp_line(doc)}\n"
