"""Braking benchmark: every braking controller from N random states at maximum joint velocity.

    python benchmarks/braking.py [--states 50] [--seed 20240] [--limit-scale 0.5] [--json PATH]
                                 [--robots MODEL,MODEL,...]

States: positions uniform within the joint limits shrunk by 10 % of each half-range, every joint
at its maximum velocity with a random sign. Each controller brakes from every state in the
continuous-plant simulation (BrakingSimulator); one table row per controller. Runs that never come
to rest within the simulator's time cap count as infinitely long in the stop-time statistics and
are listed in the `not at rest` column.

One table per robot, in the order given (default: the data-sheet LWR 4+, then the same arm with
its drive train, lwr4plus_drive.urdf); every robot brakes from the same states when their limits
agree (the states are drawn from each robot's limits with the same seed).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.braking import BrakingParams
from drake_brake.braking_simulator import BrakingSimulator
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.metrics import chattering
from drake_brake.robot import DEFAULT_MODEL, JointLimits

CONFIGS = (
    ("joint_damping", "none"),
    ("joint_damping", "oscillation_check"),
    ("hypercube", "oscillation_check"),
    ("simultaneous", "none"),
    ("simultaneous", "small_region"),
    ("simultaneous", "oscillation_check"),
)
DRIVE_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
DEFAULT_ROBOTS = (DEFAULT_MODEL, DRIVE_MODEL)
DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "braking.json"
MARGIN = 0.1  # fraction of each joint's half-range kept clear of its position limits
CHATTER_WINDOW = 0.02  # s


def sample_states(limits: JointLimits, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(Q, V), each (count, n): uniform positions inside the shrunk limits, V = ±max velocity."""
    rng = np.random.default_rng(seed)
    lo, hi = limits.position_lower, limits.position_upper
    mid, half = (lo + hi) / 2, (1 - MARGIN) * (hi - lo) / 2
    Q = mid + half * rng.uniform(-1.0, 1.0, size=(count, len(lo)))
    V = limits.velocity * rng.choice([-1.0, 1.0], size=(count, len(lo)))
    return Q, V


def bench(controller: str, smoothing: str, Q, V, limit_scale: float, model: str) -> dict:
    """Runs one controller from every state; per-state results and their summary."""
    sim = BrakingSimulator(
        BrakingParams(controller=controller, smoothing=smoothing, limit_scale=limit_scale),
        model=model,
    )
    dynamics = Dynamics(sim.robot.plant)
    effort = sim.robot.limits.effort
    stop_time, stop_distance, torque_ratio, chatter, wall = [], [], [], [], []
    speed_ratio = []
    for q0, v0 in zip(Q, V, strict=True):
        start = time.perf_counter()
        log = sim.run(q0, v0)
        wall.append(time.perf_counter() - start)
        stop_time.append(log.stop_time)
        stop_distance.append(log.stop_distance)
        torque_ratio.append(float(np.max(np.abs(log.tau) / effort)))
        speed_ratio.append(float(np.max(np.abs(log.v) / sim.robot.limits.velocity)))
        chatter.append(chattering(log, dynamics, limit_scale * effort, window=CHATTER_WINDOW))
    # Not at rest: infinitely long for the statistics, so they are never flattered.
    t = np.where(np.isnan(stop_time), np.inf, stop_time)
    return {
        "controller": controller,
        "smoothing": smoothing,
        "stop_time_median": float(np.median(t)),
        "stop_time_max": float(np.max(t)),
        "stop_distance_median": float(np.median(stop_distance)),
        "stop_distance_max": float(np.max(stop_distance)),
        "torque_ratio_max": float(np.max(torque_ratio)),
        # Coupling can speed a joint up while the arm brakes (the thesis' fig. 3.1 shows it).
        "speed_ratio_max": float(np.max(speed_ratio)),
        "chattering_median": float(np.median(chatter)),
        "chattering_max": int(np.max(chatter)),
        "not_at_rest": int(np.count_nonzero(np.isnan(stop_time))),
        "wall_time_median": float(np.median(wall)),
        "per_state": {
            "stop_time": stop_time,
            "stop_distance": stop_distance,
            "torque_ratio": torque_ratio,
            "speed_ratio": speed_ratio,
            "chattering": chatter,
            "wall_time": wall,
        },
        "max_time": sim.max_time,
        "rest_velocity": sim.rest_velocity,
        "settle": sim.settle,
    }


def _seconds(x: float, cap: float) -> str:
    return f">{cap:g} s" if math.isinf(x) else f"{x:.3f}"


def table(results: list[dict]) -> str:
    head = (
        f"{'controller':34s} {'t_stop med':>10s} {'t_stop max':>10s} {'d_ee med':>9s} "
        f"{'d_ee max':>9s} {'max|τ|/τmax':>11s} {'max|q̇|/q̇max':>12s} {'chatter med':>11s} "
        f"{'chatter max':>11s} "
        f"{'not at rest':>11s} {'wall/run':>9s}"
    )
    units = (
        f"{'':34s} {'s':>10s} {'s':>10s} {'m':>9s} {'m':>9s} {'':>11s} {'':>12s} {'changes':>11s} "
        f"{'changes':>11s} {'':>11s} {'ms':>9s}"
    )
    lines = [head, units, "-" * len(head)]
    for r in results:
        cap = r["max_time"]
        lines.append(
            f"{r['controller'] + '+' + r['smoothing']:34s} "
            f"{_seconds(r['stop_time_median'], cap):>10s} {_seconds(r['stop_time_max'], cap):>10s} "
            f"{r['stop_distance_median']:9.4f} {r['stop_distance_max']:9.4f} "
            f"{r['torque_ratio_max']:11.4f} {r['speed_ratio_max']:12.3f} "
            f"{r['chattering_median']:11.1f} "
            f"{r['chattering_max']:11d} {r['not_at_rest']:11d} "
            f"{1e3 * r['wall_time_median']:9.1f}"
        )
    return "\n".join(lines)


def _json_safe(x):
    """NaN/inf become null: JSON has no such numbers."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_safe(v) for v in x]
    return x


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--states", type=int, default=50, help="number of random states (default 50)")
    p.add_argument("--seed", type=int, default=20240, help="random seed (default 20240)")
    p.add_argument(
        "--limit-scale",
        type=float,
        default=0.5,
        help="fraction of the effort limits braking may use, in (0, 1] (default 0.5)",
    )
    p.add_argument("--json", type=Path, default=DEFAULT_JSON, help=f"default {DEFAULT_JSON}")
    robots = p.add_mutually_exclusive_group()
    robots.add_argument(
        "--robots",
        default=",".join(DEFAULT_ROBOTS),
        help="comma-separated robot models, one table each (default: the LWR 4+, then "
        "lwr4plus_drive.urdf)",
    )
    robots.add_argument("--robot", help="one robot model only (same as --robots MODEL)")
    args = p.parse_args(argv)
    models = [args.robot] if args.robot else [m for m in args.robots.split(",") if m]
    try:
        if args.states < 1:
            raise DrakeBrakeError(f"--states must be ≥ 1, got {args.states}")
        if not (math.isfinite(args.limit_scale) and 0 < args.limit_scale <= 1):
            raise DrakeBrakeError(f"--limit-scale must be in (0, 1], got {args.limit_scale}")
        if args.json.exists() and args.json.is_dir():
            raise DrakeBrakeError(f"--json: '{args.json}' is a directory")
        if not models:
            raise DrakeBrakeError("--robots: no robot model given")
        limits = [BrakingSimulator(BrakingParams(), model=m).robot.limits for m in models]
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    arms = []
    for model, arm_limits in zip(models, limits, strict=True):
        Q, V = sample_states(arm_limits, args.states, args.seed)
        start = time.perf_counter()
        results = [bench(c, s, Q, V, args.limit_scale, model) for c, s in CONFIGS]
        total = time.perf_counter() - start
        r0 = results[0]
        print(
            f"{model}: braking from {args.states} states (seed {args.seed}), every joint at ±max "
            f"velocity, braking torque ≤ {args.limit_scale:g}·τ_max; rest: all |q̇| ≤ "
            f"{r0['rest_velocity']:g} rad/s, time cap {r0['max_time']:g} s; chattering: sign "
            f"changes of τ − Cq̇ − g, all joints, last {1e3 * CHATTER_WINDOW:g} ms of the log "
            f"({1e3 * r0['settle']:g} ms after rest)."
        )
        print(table(results))
        print(f"total wall time {total:.1f} s\n")
        arms.append(
            {
                "robot": model,
                "initial_states": {"q": Q.tolist(), "v": V.tolist()},
                "controllers": results,
                "total_wall_time": total,
            }
        )

    args.json.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "command": "python benchmarks/braking.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "states": args.states,
        "seed": args.seed,
        "limit_scale": args.limit_scale,
        "position_margin": MARGIN,
        "chattering_window": CHATTER_WINDOW,
        # The first robot's results at the top level, as before there were several.
        **arms[0],
        "robots": arms,
    }
    write(args.json, _json_safe(report))
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
