"""`drake-brake figures`: the thesis' braking figures 3.1, 3.6, 3.7 and 3.9 as PNG files.

Every figure comes from one braking run of the continuous-plant simulation (BrakingSimulator) per
controller, all from the same state: a pose within the joint limits, every joint at its maximum
velocity (the thesis' §3.4 setting, with the braking torque limited to limit_scale·τ_max).
"""

from __future__ import annotations

import argparse
import math
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_brake.braking import BrakingParams
from drake_brake.braking_simulator import BrakingLog, BrakingSimulator
from drake_brake.commands.common import check_writable
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, Robot

DEFAULT_OUT = "out/figures"
DEFAULT_LIMIT_SCALE = 0.5

# name -> (controller, smoothing): the runs the figures draw.
RUNS = {
    "joint_damping": ("joint_damping", "none"),
    "simultaneous": ("simultaneous", "none"),
    "small_region": ("simultaneous", "small_region"),
    "oscillation_check": ("simultaneous", "oscillation_check"),
}
FILES = {
    "fig_3_1": "fig_3_1_joint_damping_velocities.png",
    "fig_3_6": "fig_3_6_simultaneous_velocities.png",
    "fig_3_7": "fig_3_7_simultaneous_torques.png",
    "fig_3_9": "fig_3_9_smoothing_torques.png",
}


class _Parser(argparse.ArgumentParser):
    """Argument errors become DrakeBrakeError, so the cli reports them and exits 2."""

    def error(self, message):
        raise DrakeBrakeError(f"figures: {message}")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="drake-brake figures",
        description="Draw the thesis' braking figures 3.1, 3.6, 3.7 and 3.9 as PNG files.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    p.add_argument(
        "--state",
        type=float,
        nargs="+",
        metavar="Q",
        help="initial joint positions q1..qn, rad (default: the robot's typical pose, `pose` in "
        "its .robot.yaml, else the middle of the joint ranges); "
        "every joint starts at its maximum velocity",
    )
    p.add_argument(
        "--robot",
        default=DEFAULT_MODEL,
        help="robot model (URDF/SDFormat path or package:// URL); default: the LWR 4+",
    )
    p.add_argument(
        "--limit-scale",
        type=float,
        default=DEFAULT_LIMIT_SCALE,
        help="fraction of the effort limits braking may use, in (0, 1] (default 0.5)",
    )
    return p


def run(
    q0: Sequence[float] | None = None,
    v0: Sequence[float] | None = None,
    *,
    limit_scale: float = DEFAULT_LIMIT_SCALE,
    model: str = DEFAULT_MODEL,
) -> dict[str, BrakingLog]:
    """One braking log per entry of RUNS on the robot `model`, all from (q0, v0); q0 defaults to
    the robot's typical pose, v0 to +max velocity."""
    if not (math.isfinite(limit_scale) and 0.0 < limit_scale <= 1.0):
        raise DrakeBrakeError(f"--limit-scale must be in (0, 1], got {limit_scale}")
    logs = {}
    for name, (controller, smoothing) in RUNS.items():
        params = BrakingParams(controller=controller, smoothing=smoothing, limit_scale=limit_scale)
        sim = BrakingSimulator(params, model=model)
        robot = sim.robot
        q = np.asarray(typical_pose(robot) if q0 is None else q0, dtype=float)
        v = robot.limits.velocity if v0 is None else np.asarray(v0, dtype=float)
        if q.shape != (robot.n,):
            raise DrakeBrakeError(
                f"--state needs {robot.n} joint positions (q1..q{robot.n}, rad), got {q.size}"
            )
        logs[name] = sim.run(*robot.check_state(q, v))
    return logs


def typical_pose(robot: Robot) -> np.ndarray:
    """The robot's own typical pose (its defaults file), else the middle of its joint ranges."""
    if robot.defaults.pose:
        return np.asarray(robot.defaults.pose, dtype=float)
    return 0.5 * (robot.limits.position_lower + robot.limits.position_upper)


def _stop_label(log: BrakingLog, t_end: float) -> str:
    if not log.stopped:
        return f"not at rest by t = {log.t[-1]:.3f} s"
    beyond = f", beyond the {t_end:.2f} s shown" if log.stop_time > t_end else ""
    return f"at rest at t = {log.stop_time:.3f} s{beyond}"


def _plot_joints(ax, t, y, *, steps: bool = False):
    for i in range(y.shape[1]):
        ax.plot(t, y[:, i], label=f"q{i + 1}", lw=1.2, drawstyle="steps-post" if steps else None)


def _mark_stop(ax, log: BrakingLog, t_end: float):
    if log.stopped and log.stop_time <= t_end:
        ax.axvline(log.stop_time, color="k", ls="--", lw=0.8)


def _window(log: BrakingLog, t_end: float) -> slice:
    return slice(0, int(np.searchsorted(log.t, t_end, side="right")))


def _figure(plt, title: str, stop_text: str):
    fig, ax = plt.subplots(figsize=(8.5, 4.5), layout="constrained")
    fig.suptitle(title)
    if stop_text:
        ax.set_title(stop_text, fontsize=9)
    return fig, ax


def _save(plt, fig, ax, path: Path) -> Path:
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=7, fontsize=9)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _velocities(plt, log: BrakingLog, t_end: float, title: str):
    """Joint velocities of one run up to t_end, with its stop marked."""
    w = _window(log, t_end)
    fig, ax = _figure(plt, title, _stop_label(log, t_end))
    _plot_joints(ax, log.t[w], log.v[w])
    _mark_stop(ax, log, t_end)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set(xlabel="time (s)", ylabel="joint velocity q̇ (rad/s)", xlim=(0, t_end))
    return fig, ax


def _zoom_on_rest(ax, log: BrakingLog) -> None:
    """An inset at the end of braking, where bang-bang control leaves the velocities chattering."""
    zoom = ax.inset_axes([0.5, 0.4, 0.47, 0.55])
    t_zero = log.t[int(np.argmax(np.all(np.abs(log.v) < 0.1, axis=1)))]
    z = slice(0, int(np.searchsorted(log.t, t_zero + 0.01)))
    _plot_joints(zoom, log.t[z], log.v[z])
    zoom.axhline(0, color="0.6", lw=0.6)
    zoom.set(xlim=(t_zero - 0.003, t_zero + 0.01), ylim=(-0.15, 0.15))
    zoom.set_title("zoom: velocities chattering about zero", fontsize=8)
    zoom.tick_params(labelsize=7)
    zoom.grid(alpha=0.3)


def _fig_3_9(plt, logs: dict[str, BrakingLog], t_end: float, scale: str, path: Path) -> Path:
    """The simultaneous run and its two smoothings, stacked on one time axis."""
    panels = (
        ("simultaneous", "original (Algorithm 2)"),
        ("small_region", "small region (3.11)"),
        ("oscillation_check", "oscillation check (Algorithm 3)"),
    )
    fig, axes = plt.subplots(3, 1, figsize=(8.5, 9), sharex=True, sharey=True, layout="constrained")
    for ax, (key, label) in zip(axes, panels, strict=True):
        log = logs[key]
        w = _window(log, t_end)
        _plot_joints(ax, log.t[w], log.tau[w], steps=True)
        _mark_stop(ax, log, t_end)
        ax.set(ylabel="τ (N·m)", xlim=(0, t_end))
        ax.set_title(f"{label}: {_stop_label(log, t_end)}", fontsize=10)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(
        f"Fig. 3.9 — torques of simultaneous braking, with and without smoothing ({scale})"
    )
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=7, fontsize=9)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def draw(logs: dict[str, BrakingLog], out: Path, *, limit_scale: float) -> list[Path]:
    """Writes the four PNG files into the existing directory `out`; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scale = f"torque limits × {limit_scale:g}"
    paths = []
    # Fig. 3.1: joint damping, the whole run.
    log = logs["joint_damping"]
    title = f"Fig. 3.1 — joint velocities, joint damping braking ({scale})"
    paths.append(_save(plt, *_velocities(plt, log, log.t[-1], title), out / FILES["fig_3_1"]))
    # The simultaneous figures share one window: until the smoothed runs have settled. The plain
    # run chatters on past it; the stop label says how long.
    t_end = max(logs[k].t[-1] for k in ("small_region", "oscillation_check"))
    log = logs["simultaneous"]
    title = f"Fig. 3.6 — joint velocities, simultaneous braking ({scale})"
    fig, ax = _velocities(plt, log, t_end, title)
    _zoom_on_rest(ax, log)
    paths.append(_save(plt, fig, ax, out / FILES["fig_3_6"]))
    title = "Fig. 3.7 — torques, simultaneous braking without smoothing (1 kHz hold)"
    fig, ax = _figure(plt, title, _stop_label(log, t_end))
    w = _window(log, t_end)
    _plot_joints(ax, log.t[w], log.tau[w], steps=True)
    _mark_stop(ax, log, t_end)
    ax.set(xlabel="time (s)", ylabel="joint torque τ (N·m)", xlim=(0, t_end))
    paths.append(_save(plt, fig, ax, out / FILES["fig_3_7"]))
    paths.append(_fig_3_9(plt, logs, t_end, scale, out / FILES["fig_3_9"]))
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    out = Path(args.out)
    check_writable(out, "--out", folder=True)
    # Validates the state and scale; nothing is written before this succeeds.
    logs = run(args.state, limit_scale=args.limit_scale, model=args.robot)
    out.mkdir(parents=True, exist_ok=True)
    # Draw into a scratch directory next to `out`, then move the finished files into place.
    with tempfile.TemporaryDirectory(dir=out, prefix=".figures-") as scratch:
        drawn = draw(logs, Path(scratch), limit_scale=args.limit_scale)
        paths = [out / p.name for p in drawn]
        for src, dst in zip(drawn, paths, strict=True):
            shutil.move(src, dst)
    for path in paths:
        print(path)
    return 0
