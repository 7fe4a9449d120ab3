"""The prediction accuracy campaign (thesis §4.4, figures 4.3–4.5), run by `drake-brake validate`.

N braking states — positions along a nominal joint-space motion inside the joint limits, every
joint at its maximum velocity with a random sign — are braked in the BrakingSimulator (the truth)
and predicted by each predictor, for each braking controller. Per controller × predictor: the final
end-effector error ‖p̂_final − p_final‖ (4.15), the largest end-effector deviation over the whole
braking path (both paths compared at the simulation's control ticks, linearly interpolated, each
held at its rest point once stopped), and the compute time per prediction, FK of the samples
included (median, p99).

The truth's final point is its rest tick (first tick with every |q̇_i| ≤ rest_velocity, as the
predictors define rest). States whose simulation never comes to rest (within the simulator's time
cap) have no final point: they are left out of the error figures and counted.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_brake.braking import BrakingParams
from drake_brake.braking_simulator import BrakingSimulator
from drake_brake.checks import MIN_PREDICTION_STEP
from drake_brake.errors import DrakeBrakeError
from drake_brake.prediction import PREDICTORS, make_predictor
from drake_brake.prediction.varying_inertia import SCHEMES, VaryingInertiaPredictor
from drake_brake.robot import DEFAULT_MODEL, Robot
from drake_brake.warnings import RunWarning, prediction_accuracy

# The braking laws the campaign validates (bang-bang ones with Algorithm 3's smoothing: without it
# they chatter at rest, and neither the truth nor a prediction has a rest point).
CAMPAIGN_CONTROLLERS = {
    "joint_damping": BrakingParams(controller="joint_damping", smoothing="oscillation_check"),
    "hypercube": BrakingParams(controller="hypercube", smoothing="oscillation_check"),
    "simultaneous": BrakingParams(controller="simultaneous", smoothing="oscillation_check"),
}
CONTROLLER_NAMES = tuple(CAMPAIGN_CONTROLLERS)
DEFAULT_STATES = 50
DEFAULT_SEED = 0
DEFAULT_STEP = 0.01
DEFAULT_REPEATS = 3
MAX_STATES = 10_000

# The nominal motion: q(s) = centre + amplitude·sin(2π·cycles·s + phase), s ∈ [0, 1]; a smooth
# sweep of every joint over most of its range. Centre and amplitude are the robot's own
# (sweep_centre, sweep_amplitude in its defaults file), else the middle of each joint's range and
# 60 % of its half-width; the sweep must keep SWEEP_MARGIN inside the limits so that braking from
# full speed does not run past them.
SWEEP_CYCLES = (1.0, 1.5, 2.0, 1.0, 2.5, 1.5, 3.0)  # repeated for arms with more joints
SWEEP_PHASE_STEP = 0.5  # rad between joints
SWEEP_MARGIN = 0.3  # rad


def sweep(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(centre, amplitude) of the campaign's nominal motion for `robot`, rad."""
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    d = robot.defaults
    centre = np.asarray(d.sweep_centre, dtype=float) if d.sweep_centre else 0.5 * (lo + hi)
    if d.sweep_amplitude:
        amplitude = np.asarray(d.sweep_amplitude, dtype=float)
    else:
        amplitude = 0.6 * 0.5 * (hi - lo)
    if np.any(centre - amplitude < lo + SWEEP_MARGIN) or np.any(
        centre + amplitude > hi - SWEEP_MARGIN
    ):
        raise DrakeBrakeError(
            f"robot defaults: the campaign sweep (centre {centre.tolist()} ± amplitude "
            f"{amplitude.tolist()} rad) must stay {SWEEP_MARGIN} rad inside the joint limits"
        )
    return centre, amplitude


def campaign_states(
    robot: Robot, count: int, seed: int = DEFAULT_SEED
) -> tuple[np.ndarray, np.ndarray]:
    """(Q, V), each (count, n): Q along the nominal motion, V = ±v_max per joint (seeded signs)."""
    centre, amplitude = sweep(robot)
    n = robot.n
    cycles = np.resize(SWEEP_CYCLES, n)
    phase = SWEEP_PHASE_STEP * np.arange(n)
    s = np.linspace(0.0, 1.0, count, endpoint=False)[:, None]
    Q = centre + amplitude * np.sin(2 * np.pi * cycles * s + phase)
    rng = np.random.default_rng(seed)
    V = robot.limits.velocity * rng.choice([-1.0, 1.0], size=Q.shape)
    return Q, V


@dataclasses.dataclass
class CampaignResult:
    """One controller × predictor over the campaign's states (arrays indexed by state)."""

    controller: str
    predictor: str
    final_error: np.ndarray  # (N, 3) m, p̂_final − p_final (predicted minus simulated)
    path_error: np.ndarray  # (N,) m, max over the path of ‖p̂(t) − p(t)‖
    compute_ms: np.ndarray  # (N·repeats,) ms per prediction, FK included (wall clock)
    cpu_ms: np.ndarray  # (N·repeats,) ms of this thread's CPU time per prediction
    samples: np.ndarray  # (N,) rows per prediction (each one FK)
    stop_time: np.ndarray  # (N,) s, predicted (inf: no rest predicted)
    true_stop_time: np.ndarray  # (N,) s, simulated (nan: no rest within the simulator's cap)
    scheme: str | None = None  # varying_inertia's scheme (start, midpoint), None for the others
    step: float = DEFAULT_STEP  # s, the varying-inertia step Δ (the campaign's, for every row)

    @property
    def final_error_norm(self) -> np.ndarray:
        return np.linalg.norm(self.final_error, axis=1)

    def summary(self) -> dict:
        """Error figures over the states whose simulation came to rest (a braking run that never
        stops has no final point to predict; they are counted in n_truth_not_at_rest)."""
        valid = np.isfinite(self.true_stop_time)
        d = self.final_error_norm[valid]
        path = self.path_error[valid]
        stop_error = np.abs(self.stop_time - self.true_stop_time)[valid]

        def stat(f, x):
            return _num(f(x)) if len(x) else None

        return {
            "controller": self.controller,
            "predictor": self.predictor,
            "scheme": self.scheme,
            "n_states": len(self.path_error),
            "max_final_error_m": stat(np.max, d),
            "median_final_error_m": stat(np.median, d),
            "max_path_error_m": stat(np.max, path),
            "median_path_error_m": stat(np.median, path),
            "median_compute_ms": _num(np.median(self.compute_ms)),
            "p99_compute_ms": _num(np.percentile(self.compute_ms, 99)),
            "median_cpu_ms": _num(np.median(self.cpu_ms)),
            "median_samples": _num(np.median(self.samples)),
            "max_stop_time_error_s": stat(np.max, stop_error),
            "n_truth_not_at_rest": int(np.sum(~valid)),
            "n_prediction_not_at_rest": int(np.sum(~np.isfinite(self.stop_time))),
        }

    def warnings(self) -> list[RunWarning]:
        """What this row's figures do not vouch for (warnings.prediction_accuracy)."""
        return prediction_accuracy(self.summary(), step=self.step)


def _num(x) -> float | None:
    """A JSON-safe float: NaN/inf (a run that never came to rest) become null."""
    x = float(x)
    return x if math.isfinite(x) else None


def path_error(t_true, ee_true, t_pred, ee_pred, dt: float) -> float:
    """Largest ‖p̂(t) − p(t)‖ on a dt grid covering both paths, each held at its end."""
    end = max(float(t_true[-1]), float(t_pred[-1]))
    t = np.append(np.arange(0.0, end, dt), end)  # both ends reached: ≥ the final error
    dev = np.zeros(len(t))
    for axis in range(3):
        a = np.interp(t, t_true, ee_true[:, axis])
        b = np.interp(t, t_pred, ee_pred[:, axis])
        dev += (a - b) ** 2
    return float(np.sqrt(np.max(dev)))


def check_choice(
    field: str, value: str, allowed: Sequence[str], *, all_allowed: bool = True
) -> tuple[str, ...]:
    if all_allowed and value == "all":
        return tuple(allowed)
    if value not in allowed:
        also = " or all" if all_allowed else ""
        raise DrakeBrakeError(f"{field}: unknown '{value}'; allowed: {', '.join(allowed)}{also}")
    return (value,)


def check_run_args(states: int, step: float, repeats: int) -> None:
    if not (isinstance(states, int | np.integer) and 1 <= states <= MAX_STATES):
        raise DrakeBrakeError(f"states must be an integer in [1, {MAX_STATES}], got {states}")
    if not (isinstance(step, float | int) and math.isfinite(step) and step >= MIN_PREDICTION_STEP):
        raise DrakeBrakeError(
            f"step must be ≥ {MIN_PREDICTION_STEP:g} s (finer steps make a prediction last "
            f"hours), got {step}"
        )
    if not (isinstance(repeats, int | np.integer) and 1 <= repeats <= 1000):
        raise DrakeBrakeError(f"repeats must be an integer in [1, 1000], got {repeats}")


class ProgressBar:
    """A plain text bar on stderr: [#####.....] 12/150 label. Redrawn in place on a terminal;
    written to a file or pipe, only every tenth of the way, one line each."""

    def __init__(self, total: int, *, enabled: bool = True, width: int = 30):
        self.total, self.done, self.enabled, self.width = total, 0, enabled, width
        self._tty = sys.stderr.isatty()

    def update(self, label: str = "") -> None:
        self.done += 1
        if not self.enabled:
            return
        if not self._tty:
            step = max(1, self.total // 10)
            if self.done % step == 0 or self.done == self.total:
                sys.stderr.write(f"{self.done}/{self.total} {label}\n")
            return
        filled = int(self.width * self.done / max(self.total, 1))
        bar = "#" * filled + "." * (self.width - filled)
        end = "\n" if self.done >= self.total else ""
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total} {label:40s}{end}")
        sys.stderr.flush()


def run(
    *,
    states: int = DEFAULT_STATES,
    seed: int = DEFAULT_SEED,
    controllers: Sequence[str] = CONTROLLER_NAMES,
    predictors: Sequence[str] = PREDICTORS,
    step: float = DEFAULT_STEP,
    repeats: int = DEFAULT_REPEATS,
    progress: bool = False,
    scheme: str | None = None,
    model: str = DEFAULT_MODEL,
) -> list[CampaignResult]:
    """The campaign: one CampaignResult per controller × predictor, in that order, on the robot
    `model` (a URDF/SDFormat path or package:// URL; frames from its defaults file).

    `scheme` is the varying-inertia predictor's (start or midpoint; None: its per-law default).
    """
    check_run_args(states, step, repeats)
    if scheme is not None:
        check_choice("scheme", scheme, SCHEMES, all_allowed=False)
    for c in controllers:
        check_choice("controller", c, CONTROLLER_NAMES)
    for p in predictors:
        check_choice("predictor", p, PREDICTORS)
    bar = ProgressBar(len(controllers) * states, enabled=progress)
    results = []
    for controller in controllers:
        sim = BrakingSimulator(CAMPAIGN_CONTROLLERS[controller], model=model)
        results += _run_controller(
            sim, controller, predictors, states, seed, step, repeats, scheme, bar
        )
    return results


def _run_controller(
    sim: BrakingSimulator,
    controller: str,
    predictors: Sequence[str],
    states: int,
    seed: int,
    step: float,
    repeats: int,
    scheme: str | None,
    bar: ProgressBar,
) -> list[CampaignResult]:
    """One controller of the campaign: its simulator and predictors over every state."""
    robot = sim.robot
    law = sim.law  # the very law the simulated controller runs
    dt = law.control_period
    built = {p: make_predictor(p, robot=robot, law=law, step=step) for p in predictors}
    if "varying_inertia" in built:
        built["varying_inertia"] = VaryingInertiaPredictor(
            robot=robot, law=law, step=step, scheme=scheme
        )
    Q, V = campaign_states(robot, states, seed)
    acc = {
        p: {k: [] for k in ("final", "path", "ms", "cpu", "n", "stop", "true_stop")}
        for p in predictors
    }
    for q0, v0 in zip(Q, V, strict=True):
        log = sim.run(q0, v0)
        k = log.stop_index if log.stopped else len(log.t) - 1
        t_true, ee_true = log.t[: k + 1], log.ee[: k + 1]
        for name, predictor in built.items():
            prediction = predictor.predict(q0, v0)  # also warms the caches
            a = acc[name]
            _time_predictions(predictor, q0, v0, repeats, a)
            a["n"].append(len(prediction.t))
            a["final"].append(prediction.final_ee - ee_true[-1])
            a["path"].append(path_error(t_true, ee_true, prediction.t, prediction.ee, dt))
            a["stop"].append(prediction.stop_time)
            a["true_stop"].append(log.stop_time)
        bar.update(controller)
    return [
        CampaignResult(
            controller=controller,
            predictor=name,
            final_error=np.array(acc[name]["final"]),
            path_error=np.array(acc[name]["path"]),
            compute_ms=np.array(acc[name]["ms"]),
            cpu_ms=np.array(acc[name]["cpu"]),
            samples=np.array(acc[name]["n"]),
            stop_time=np.array(acc[name]["stop"]),
            true_stop_time=np.array(acc[name]["true_stop"]),
            scheme=getattr(built[name], "scheme", None),
            step=step,
        )
        for name in predictors
    ]


def _time_predictions(predictor, q0, v0, repeats: int, a: dict) -> None:
    """`repeats` timed predictions from (q0, v0): wall and thread-CPU ms into a["ms"], a["cpu"]."""
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.thread_time()
        predictor.predict(q0, v0)
        a["ms"].append(1e3 * (time.perf_counter() - start))
        a["cpu"].append(1e3 * (time.thread_time() - cpu))


def format_warnings(results: Sequence[CampaignResult]) -> list[str]:
    """One line per warning of every row, `WARNING [code]: message`."""
    return [f"WARNING [{w.code}]: {w.message}" for r in results for w in r.warnings()]


def format_table(results: Sequence[CampaignResult]) -> str:
    head = (
        f"{'controller':14s} {'predictor':17s} {'N':>4s} {'max final':>10s} {'med final':>10s} "
        f"{'max path':>10s} {'med ms':>8s} {'p99 ms':>8s}"
    )
    lines = [head, "-" * len(head)]
    for r in results:
        s = r.summary()

        def f(key, scale=1.0, fmt="10.5f", s=s):
            return f"{s[key] * scale:{fmt}}" if s[key] is not None else f"{'n/a':>{fmt[:-2]}}"

        lines.append(
            f"{r.controller:14s} {r.predictor:17s} {s['n_states']:4d} "
            f"{f('max_final_error_m')} {f('median_final_error_m')} {f('max_path_error_m')} "
            f"{f('median_compute_ms', fmt='8.3f')} {f('p99_compute_ms', fmt='8.3f')}"
        )
    return "\n".join(lines)


def plot(results: Sequence[CampaignResult], directory: Path) -> list[Path]:
    """Per predictor: errors_<predictor>.png (final-error vectors, like figs 4.3/4.4) and
    compute_<predictor>.png (compute time per state, like fig 4.5)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for predictor in dict.fromkeys(r.predictor for r in results):
        rows = [r for r in results if r.predictor == predictor]
        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        for r in rows:
            d = 1e3 * r.final_error
            worst = 1e3 * np.max(r.final_error_norm)
            ax.scatter(d[:, 0], d[:, 1], d[:, 2], label=f"{r.controller} (max {worst:.2f} mm)")
        ax.set_xlabel("x error [mm]")
        ax.set_ylabel("y error [mm]")
        ax.set_zlabel("z error [mm]")
        ax.set_title(f"final end-effector error, {predictor} ({len(rows[0].path_error)} states)")
        ax.legend(fontsize=8)
        path = directory / f"errors_{predictor}.png"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
        fig, ax = plt.subplots(figsize=(7, 4))
        for r in rows:
            ms = r.compute_ms.reshape(len(r.path_error), -1).mean(axis=1)
            ax.plot(np.arange(1, len(ms) + 1), ms, "o-", ms=3, label=r.controller)
        ax.set_xlabel("state")
        ax.set_ylabel("compute time per prediction [ms]")
        ax.set_yscale("log")
        ax.set_title(f"compute time, {predictor} (FK of the samples included)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        path = directory / f"compute_{predictor}.png"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written


def write_json(results: Sequence[CampaignResult], path: Path, **meta) -> None:
    doc = {
        **meta,
        "results": [
            {**r.summary(), "warnings": [w.as_dict() for w in r.warnings()]} for r in results
        ],
    }
    path.write_text(json.dumps(doc, indent=2) + "\n")
