"""Each imperfection of the real world, alone, at its declared bound, on the shipped scenarios.

    python benchmarks/imperfections.py [--scenarios sphere,sphere_fast,plane,sphere_real]
        [--json PATH]

For every scenario and imperfection (the scenario's own text with one `truth`/`sensing`/`actuation`
/`known` setting added, the safety layer told of it where the scenario can say so): whether the
arm braked and collided, its final distance minus ε (negative: it ended inside ε), the largest
joint speed over its limit during braking, the drift after rest, and whether the summary says a
declared bound was exceeded. The last rows go beyond a bound on purpose.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.errors import DrakeBrakeError
from drake_brake.runner import run
from drake_brake.scenario import load_scenario

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "imperfections.json"
# The shipped 2 kg payload's shape (sphere_real.yaml), its moments scaled with the mass.
PAYLOAD = "payload: {mass: %g, com: [0.0, 0.0, 0.05], inertia: [%g, %g, %g]}"


def payload(mass: float) -> str:
    return PAYLOAD % (mass, *(0.001 * mass,) * 3)


DATA_SHEET = "package://drake_brake_models/lwr4plus.urdf"
DRIVE = "package://drake_brake_models/lwr4plus_drive.urdf"
KNOWN = "known: {payload_mass: [0, 3]}"
IMPERFECTIONS = {
    "none": "",
    "latency 1 + 1 ticks": "{sensing: {latency_ticks: 1}, actuation: {latency_ticks: 1}}",
    "encoder 1e-5 rad + noise 5e-4 rad, 0.05 rad/s": (
        "sensing: {position_resolution: 1.0e-5, position_noise: 5.0e-4, velocity_noise: 0.05}"
    ),
    "payload 2 kg, known [0, 3] kg": f"{{truth: {{{payload(2.0)}}}, {KNOWN}}}",
    "payload 3 kg, known [0, 3] kg": f"{{truth: {{{payload(3.0)}}}, {KNOWN}}}",
    "Coulomb friction 5/5/3/3/1/0.5/0.01 N·m": (
        "truth: {friction: {coulomb: [5, 5, 3, 3, 1, 0.5, 0.01], smoothing: 0.05}}"
    ),
    "link masses +10 %, known [0.9, 1.1]": (
        "{truth: {mass_scale: 1.1}, known: {mass_scale: [0.9, 1.1]}}"
    ),
    "beyond: latency 3 ticks, told 1": "sensing: {latency_ticks: 3, assumed_latency_ticks: 1}",
    "beyond: payload 2 kg, told none": (
        f"{{truth: {{{payload(2.0)}}}, known: {{payload_mass: [0, 0]}}}}"
    ),
    "beyond: link masses +10 %, told none": (
        "{truth: {mass_scale: 1.1}, known: {mass_scale: [1, 1]}}"
    ),
    "beyond: drive train unknown to the model": (
        f"{{robot: {{model: {DATA_SHEET}}}, truth: {{model: {DRIVE}}}}}"
    ),
}


BOUND_FLAGS = (
    "latency_bound_exceeded",
    "payload_bound_exceeded",
    "mass_scale_bound_exceeded",
    "model_bound_exceeded",
)


def measure(name: str, label: str, override: str) -> dict:
    scenario = load_scenario(name, override=override)
    s = run(scenario).summary
    final = s["final_distance_m"]
    return {
        "scenario": name,
        "imperfection": label,
        "braked": s["braked"],
        "collided": s["collided"],
        "final_minus_epsilon_m": None if final is None else final - scenario.threshold,
        "min_minus_epsilon_m": None
        if s["min_distance_m"] is None
        else (s["min_distance_m"] - scenario.threshold),
        "peak_velocity_ratio_braking": s["peak_joint_velocity_ratio_braking"],
        "drift_after_rest_m": s["drift_after_rest_m"],
        "bound_exceeded": any(s[k] for k in BOUND_FLAGS),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="sphere,sphere_fast,plane,sphere_real")
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args(argv)
    names = [n for n in args.scenarios.split(",") if n]
    try:
        for name in names:
            load_scenario(name)
    except DrakeBrakeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    rows = []
    print(
        f"{'scenario':12s} {'imperfection':46s} {'collided':>8s} {'final−ε mm':>10s} "
        f"{'min−ε mm':>9s} {'v/vmax':>7s} {'drift mm':>9s} {'bound exceeded':>14s}"
    )
    for name in names:
        for label, override in IMPERFECTIONS.items():
            r = measure(name, label, override)
            rows.append(r)

            def mm(x):
                return f"{1e3 * x:10.2f}" if x is not None else f"{'—':>10s}"

            v = r["peak_velocity_ratio_braking"]
            print(
                f"{name:12s} {label:46s} {str(r['collided']):>8s} {mm(r['final_minus_epsilon_m'])}"
                f" {mm(r['min_minus_epsilon_m'])[1:]} {v if v is None else f'{v:7.3f}'} "
                f"{mm(r['drift_after_rest_m'])[1:]} {str(r['bound_exceeded']):>14s}",
                flush=True,
            )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, {"rows": rows})
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
