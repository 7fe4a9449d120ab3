"""Message-to-command latency of `drake-brake guard`: from a status and a command published on
LCM to the guard's command computed from them.

    python benchmarks/guard_latency.py [--scenario iiwa14_sphere] [--count 2000] [--json PATH]

The guard runs as the command runs it (guard.Guard on memq://, in a Simulator), without real-time
pacing. Message k is a status of the arm moving along the scenario's first segment, at a fifth
of its speed (the trigger does not fire: every tick predicts), and a torque command tagged with
k in its last joint (the guard passes a nominal torque through unchanged until it brakes). Both
are published, then the simulator steps tick by tick until the guard publishes the command
tagged k. Per message: the wall time from the first publish to that command (the guard's own
processing: LCM handling, the monitor, the layer's prediction and decision, the publishing) and
the ticks it took. On a robot, add the wait for the next tick (up to one control period), the
network and the driver.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from stamp import write

from drake_brake.guard import Guard, GuardParams
from drake_brake.scenario import load_scenario

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "guard_latency.json"
TAG = 1e-3  # N·m per message index, on the last joint's nominal torque
MAX_TICKS = 10  # a message not answered within these many ticks counts as lost


class _Recorder:
    """The guard's LCM as its CommandPublisher sees it: each publish timed and decoded."""

    def __init__(self, lcm):
        self._lcm, self.sent = lcm, []

    def Publish(self, channel, data):
        self.sent.append((time.perf_counter(), lcmt_iiwa_command.decode(data).joint_torque[-1]))
        self._lcm.Publish(channel, data)


def _status(utime: int, q: np.ndarray, v: np.ndarray) -> bytes:
    msg = lcmt_iiwa_status()
    msg.utime, msg.num_joints = utime, len(q)
    msg.joint_position_measured, msg.joint_velocity_estimated = list(q), list(v)
    for field in ("joint_position_commanded", "joint_position_ipo", "joint_torque_measured",
                  "joint_torque_commanded", "joint_torque_external"):  # fmt: skip
        setattr(msg, field, [0.0] * len(q))
    return msg.encode()


def _command(utime: int, n: int, k: int) -> bytes:
    msg = lcmt_iiwa_command()
    msg.utime, msg.num_joints, msg.joint_position = utime, 0, []
    msg.num_torques, msg.joint_torque = n, [0.0] * (n - 1) + [k * TAG]
    return msg.encode()


def measure(scenario_name: str, count: int) -> dict:
    scenario = load_scenario(scenario_name)
    params = GuardParams()
    lcm = DrakeLcm("memq://")
    guard = Guard(scenario=scenario, lcm=lcm, params=params)
    recorder = _Recorder(lcm)
    guard.publisher._lcm = recorder  # times each command where it leaves the guard
    guard.warm_up()
    simulator = Simulator(guard)
    simulator.Initialize()
    context = simulator.get_mutable_context()
    period = scenario.control_period
    q0 = np.asarray(scenario.motion.initial, dtype=float)
    segment = np.asarray(scenario.motion.waypoints[0], dtype=float) - q0
    v = 0.2 * segment / scenario.motion.durations[0]
    latency, ticks, lost = [], [], 0
    for k in range(1, count + 1):
        t = context.get_time()
        utime = int(round(t * 1e6))
        start = time.perf_counter()
        lcm.Publish(params.status_channel, _status(utime, q0 + v * t, v))
        lcm.Publish(params.nominal_channel, _command(utime, len(q0), k))
        for tick in range(1, MAX_TICKS + 1):
            recorder.sent.clear()
            simulator.AdvanceTo(context.get_time() + period)
            answered = [when for when, tag in recorder.sent if round(tag / TAG) == k]
            if answered:
                latency.append(answered[0] - start)
                ticks.append(tick)
                break
        else:
            lost += 1
    if guard.GetOutputPort("braking").Eval(guard.GetMyContextFromRoot(context))[0] > 0.5:
        print("warning: the guard braked during the run (its later ticks predict no more)")
    latency_ms = 1e3 * np.array(latency)
    return {
        "scenario": scenario_name,
        "messages": count,
        "lost": lost,
        "latency_ms": {
            "median": float(np.median(latency_ms)) if latency else None,
            "p99": float(np.percentile(latency_ms, 99)) if latency else None,
            "max": float(latency_ms.max()) if latency else None,
        },
        "ticks": {str(n): ticks.count(n) for n in sorted(set(ticks))},
        "control_period_ms": 1e3 * period,
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="iiwa14_sphere")
    p.add_argument("--count", type=int, default=2000, help="messages (2000)")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args(argv)
    if args.count < 1:
        p.error("--count: must be ≥ 1")
    result = measure(args.scenario, args.count)
    lat = result["latency_ms"]
    print(
        f"{result['scenario']}: {result['messages']} messages, {result['lost']} lost; "
        f"message to command per message: median {lat['median']:.3f} ms, p99 {lat['p99']:.3f} ms"
        f", max {lat['max']:.3f} ms; ticks taken {result['ticks']} "
        f"(control period {result['control_period_ms']:g} ms)"
    )
    write(args.json, result)
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
