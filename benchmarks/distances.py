"""Signed distances robot shape × obstacle shape: Drake 1.51's, coal's, and an exact oracle.

    python benchmarks/distances.py [--samples 2000] [--seed 0] [--json PATH]

For each pair of a robot shape (the LWR model's link cylinders and elbow spheres) and an obstacle
shape (sphere, box, half-space), random poses of the robot shape near the obstacle; where the
exact distance is in (0, 0.3) m: Drake's ComputeSignedDistancePairClosestPoints, coal's distance
and the oracle (closed forms for spheres and half-spaces; for a box, the convex program
min over points x of the shape of the point-to-box distance, solved by SLSQP). The table gives
the largest over-estimate (the unsafe direction) and under-estimate of each against the oracle;
drake_brake's Clearance uses coal for every pair without a sphere (distance/pairs.py).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import coal
import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    HalfSpace,
    ProximityProperties,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from scipy.optimize import minimize
from stamp import write  # benchmarks/stamp.py: the commit and machine

from drake_brake.distance.shapes import distance_request

DEFAULT_JSON = Path(__file__).resolve().parent / "results" / "distances.json"
ROBOT_SHAPES = {  # from models/lwr4plus.urdf
    "cylinder r0.07 l0.2 (upper arm)": Cylinder(0.07, 0.2),
    "cylinder r0.04 l0.03 (flange)": Cylinder(0.04, 0.03),
    "sphere r0.066 (elbow)": Sphere(0.066),
}
X_WO = RigidTransform(RollPitchYaw(0.3, -0.2, 0.5), [0.4, 0.3, 0.5])
OBSTACLES = {  # shape, spread of the robot shape's position about the obstacle's origin (m)
    "sphere r0.1": (Sphere(0.1), 0.45),
    "box 0.2×0.3×0.4": (Box(0.2, 0.3, 0.4), 0.5),
    "box 1×1×0.05 (table top)": (Box(1.0, 1.0, 0.05), 0.8),
    "half-space": (HalfSpace(), 0.35),
}


def to_coal(shape):
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius())
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius(), shape.length())
    if isinstance(shape, Box):
        return coal.Box(shape.width(), shape.depth(), shape.height())
    return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)


def support(shape, direction: np.ndarray) -> float:
    """h(m): the shape's support function along a unit direction m in its own frame."""
    if isinstance(shape, Sphere):
        return shape.radius()
    return shape.radius() * math.hypot(direction[0], direction[1]) + shape.length() / 2 * abs(
        direction[2]
    )


def oracle(robot, X_WR: RigidTransform, obstacle) -> float:
    """The exact distance (for positive distances)."""
    X_OR = X_WO.inverse() @ X_WR
    R, p = X_OR.rotation().matrix(), X_OR.translation()
    if isinstance(obstacle, HalfSpace):  # the lowest point's height above z = 0
        return p[2] - support(robot, R.T @ np.array([0.0, 0.0, 1.0]))
    if isinstance(obstacle, Sphere):
        # Distance from the sphere's centre to the robot shape, minus the radius.
        c = R.T @ -p  # the obstacle's centre in the robot shape's frame
        if isinstance(robot, Sphere):
            return np.linalg.norm(c) - robot.radius() - obstacle.radius()
        radial = max(math.hypot(c[0], c[1]) - robot.radius(), 0.0)
        axial = max(abs(c[2]) - robot.length() / 2, 0.0)
        return math.hypot(radial, axial) - obstacle.radius()
    h = 0.5 * np.array([obstacle.width(), obstacle.depth(), obstacle.height()])

    def squared(x):
        return float(np.sum(np.maximum(np.abs(R @ x + p) - h, 0.0) ** 2))

    if isinstance(robot, Sphere):
        r = robot.radius()
        inside = [{"type": "ineq", "fun": lambda x: r * r - x @ x}]
    else:
        r, half = robot.radius(), robot.length() / 2
        inside = [
            {"type": "ineq", "fun": lambda x: r * r - x[0] ** 2 - x[1] ** 2},
            {"type": "ineq", "fun": lambda x: half - abs(x[2])},
        ]
    fun = min(
        minimize(squared, x0, constraints=inside, method="SLSQP", tol=1e-14).fun
        for x0 in starts(robot, R.T @ -p)
    )
    return math.sqrt(max(fun, 0.0))


def starts(robot, toward: np.ndarray) -> list[np.ndarray]:
    """Starting points for the convex program: the centre, the rim (cylinder) or surface points,
    and the point of the shape nearest `toward` (the obstacle's centre, in the shape's frame)."""
    if isinstance(robot, Sphere):
        r = robot.radius()
        return [np.zeros(3), r * toward / max(np.linalg.norm(toward), 1e-12)]
    r, half = robot.radius(), robot.length() / 2
    rim = [
        np.array([r * math.cos(a), r * math.sin(a), z])
        for a in np.linspace(0.0, 2 * math.pi, 8, endpoint=False)
        for z in (-half, half)
    ]
    radial = math.hypot(toward[0], toward[1])
    scale = min(1.0, r / radial) if radial > 0 else 0.0
    nearest = np.array([toward[0] * scale, toward[1] * scale, np.clip(toward[2], -half, half)])
    return [np.zeros(3), nearest, *rim]


def measure(robot, obstacle, spread: float, samples: int, rng) -> dict:
    sg = SceneGraph()
    source = sg.RegisterSource("benchmark")
    frame = sg.RegisterFrame(source, GeometryFrame("robot"))
    g = sg.RegisterGeometry(source, frame, GeometryInstance(RigidTransform(), robot, "robot"))
    o = sg.RegisterAnchoredGeometry(source, GeometryInstance(X_WO, obstacle, "obstacle"))
    for geometry in (g, o):
        sg.AssignRole(source, geometry, ProximityProperties())
    context = sg.CreateDefaultContext()
    coal_robot, coal_obstacle = to_coal(robot), to_coal(obstacle)
    X_coal = coal.Transform3s(X_WO.rotation().matrix(), X_WO.translation())
    drake_err, coal_err, unsupported = [], [], False
    for _ in range(samples):
        R = RotationMatrix(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)))
        X_WR = RigidTransform(R, X_WO @ rng.uniform(-spread, spread, 3))
        exact = oracle(robot, X_WR, obstacle)
        if not 0.0 < exact < 0.3:
            continue
        poses = FramePoseVector()
        poses.set_value(frame, X_WR)
        sg.get_source_pose_port(source).FixValue(context, poses)
        query = sg.get_query_output_port().Eval(context)
        try:
            drake_err.append(query.ComputeSignedDistancePairClosestPoints(g, o).distance - exact)
        except RuntimeError:
            unsupported = True
        d = coal.distance(
            coal_robot,
            coal.Transform3s(R.matrix(), X_WR.translation()),
            coal_obstacle,
            X_coal,
            distance_request(),
            coal.DistanceResult(),
        )
        coal_err.append(d - exact)

    def extremes(e):
        return (float(np.max(e)), float(np.min(e))) if len(e) else (None, None)

    return {
        "pairs": len(coal_err),
        "drake_unsupported": unsupported,
        "drake_max_over_m": extremes(drake_err)[0],
        "drake_max_under_m": extremes(drake_err)[1],
        "coal_max_over_m": extremes(coal_err)[0],
        "coal_max_under_m": extremes(coal_err)[1],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--samples", type=int, default=2000, help="poses per shape pair (2000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=DEFAULT_JSON)
    args = p.parse_args(argv)
    if args.samples < 1:
        print(f"error: --samples must be ≥ 1, got {args.samples}", file=sys.stderr)
        return 2
    rng = np.random.default_rng(args.seed)
    rows = []
    print(
        f"{'robot shape':32s} {'obstacle':26s} {'pairs':>6s} {'Drake over / under [m]':>24s} "
        f"{'coal over / under [m]':>24s}"
    )
    for rname, robot in ROBOT_SHAPES.items():
        for oname, (obstacle, spread) in OBSTACLES.items():
            r = {
                "robot": rname,
                "obstacle": oname,
                **measure(robot, obstacle, spread, args.samples, rng),
            }
            rows.append(r)

            def f(x):
                return f"{x:+.1e}" if x is not None else "   n/a"

            drake = (
                "unsupported"
                if r["drake_unsupported"]
                else (f"{f(r['drake_max_over_m'])} / {f(r['drake_max_under_m'])}")
            )
            print(
                f"{rname:32s} {oname:26s} {r['pairs']:6d} {drake:>24s} "
                f"{f(r['coal_max_over_m'])} / {f(r['coal_max_under_m'])}"
            )
    args.json.parent.mkdir(parents=True, exist_ok=True)
    write(args.json, {"samples": args.samples, "seed": args.seed, "rows": rows})
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
