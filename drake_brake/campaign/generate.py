"""Random campaign scenarios: a nominal motion and obstacles on its path, from a seed.

Scenario `index` of a campaign is drawn from its own generator, `np.random.default_rng([seed,
index])`, so it does not depend on which other scenarios are drawn, in which order or on how
many workers. A candidate is drawn until one passes the kinematic checks (`reject_reason`):
the obstacles clear of the base, the start farther than ε (+ a margin) from every obstacle, and
the reference path q_d(t) (the minimum-jerk motion, sampled) going into an obstacle. That is a
pre-filter only: the tracked arm is not the reference, so the campaign confirms each kept
scenario with its unguarded simulation (`braking_enabled: false`, grid.UNGUARDED) and leaves out
those that do not collide.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np

from drake_brake.errors import DrakeBrakeError
from drake_brake.model import make_model
from drake_brake.motion import PEAK_VELOCITY_FACTOR, check_motion, minimum_jerk_trajectory
from drake_brake.scenario import (
    Motion,
    Scenario,
    load_scenario,
    scenario_to_yaml,
    validate_scenario,
)
from drake_brake.scene import Box, Plane, Sphere

# Rejection reasons, as counted in Generated.dropped.
BASE = "obstacle at the base"
START = "starts within ε (+ margin) or in collision"
MISS = "reference path misses the obstacles"
REASONS = (BASE, START, MISS)


@dataclasses.dataclass(kw_only=True)
class GeneratorParams:
    """How the random scenarios are drawn (validate() raises DrakeBrakeError naming the field)."""

    seed: int = 1  # ≥ 0, the campaign's seed
    # (0, 1]: each segment's fastest joint peaks at a fraction drawn in [½, 1] × this of its
    # velocity limit (the others slower).
    speed_fraction: float = 0.9
    limit_margin: float = 0.1  # rad, ≥ 0: waypoints stay this far inside the position limits
    max_step: float = 1.0  # rad, > 0: largest change of one joint in one segment
    min_duration: float = 0.3  # s, > 0: shortest segment
    tail: float = 0.5  # s, > 0: simulated after the motion's end
    start_margin: float = 0.01  # m, ≥ 0: the start's clearance must exceed ε by this
    penetration: float = 0.01  # m, ≥ 0: how deep the reference path must go into an obstacle
    base_clearance: float = 0.15  # m, ≥ 0: obstacles this far from the base's axis segment
    base_height: float = 0.31  # m, > 0: the base segment, from the origin up (to joint 2)
    path_step: float = 0.01  # s, > 0: sampling of the reference path for the check
    max_attempts: int = 200  # ≥ 1: candidates per scenario before giving up

    def validate(self) -> GeneratorParams:
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise DrakeBrakeError(f"seed must be an integer ≥ 0, got {self.seed}")
        if not (0 < self.speed_fraction <= 1):
            raise DrakeBrakeError(f"speed_fraction must be in (0, 1], got {self.speed_fraction}")
        for name in ("limit_margin", "start_margin", "penetration", "base_clearance"):
            if not getattr(self, name) >= 0:
                raise DrakeBrakeError(f"{name} must be ≥ 0, got {getattr(self, name)}")
        for name in ("max_step", "min_duration", "tail", "base_height", "path_step"):
            if not getattr(self, name) > 0:
                raise DrakeBrakeError(f"{name} must be > 0, got {getattr(self, name)}")
        if not (isinstance(self.max_attempts, int) and self.max_attempts >= 1):
            raise DrakeBrakeError(f"max_attempts must be an integer ≥ 1, got {self.max_attempts}")
        return self


@dataclasses.dataclass(kw_only=True)
class Generated:
    """One campaign scenario: its YAML text (None if every attempt was rejected) and the
    candidates drawn for it, with the rejected ones counted by reason."""

    index: int
    text: str | None
    drawn: int
    dropped: dict[str, int]


def rng_for(seed: int, index: int) -> np.random.Generator:
    """The independent generator of scenario `index` of campaign `seed`."""
    return np.random.default_rng([seed, index])


def draw_motion(rng: np.random.Generator, limits, params: GeneratorParams, template: Motion):
    """A random motion: an initial pose and 1–2 waypoints within the shrunk limits, each segment
    as long as its fastest joint needs to peak at its drawn fraction of its velocity limit."""
    lo = limits.position_lower + params.limit_margin
    hi = limits.position_upper - params.limit_margin
    q = rng.uniform(lo, hi)
    initial, waypoints, durations = q, [], []
    for _ in range(int(rng.integers(1, 3))):
        nxt = np.clip(q + rng.uniform(-params.max_step, params.max_step, q.size), lo, hi)
        fraction = params.speed_fraction * rng.uniform(0.5, 1.0)
        # Minimum jerk peaks at 1.875 Δq / T: T so that the fastest joint peaks at fraction.
        needed = np.max(PEAK_VELOCITY_FACTOR * np.abs(nxt - q) / (fraction * limits.velocity))
        # Rounded up to the millisecond: a longer segment only peaks lower.
        durations.append(max(params.min_duration, math.ceil(needed * 1e3) / 1e3))
        waypoints.append(nxt)
        q = nxt
    return dataclasses.replace(
        template,
        initial=[round(float(x), 6) for x in initial],
        waypoints=[[round(float(x), 6) for x in w] for w in waypoints],
        durations=durations,
    )


def _path_points(robot, context, q: np.ndarray) -> list[np.ndarray]:
    """World positions of the moving bodies' origins (the distal two thirds of the chain) and
    of the end-effector frame at q: where an obstacle is put on the path (context: the
    robot's plant's)."""
    plant = robot.plant
    plant.SetPositions(context, robot.instance, q)
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(robot.instance)]
    moving = bodies[max(2, len(bodies) // 3) :]
    points = [plant.EvalBodyPoseInWorld(context, b).translation().copy() for b in moving]
    return points + [robot.ee_position(q)]


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def draw_obstacle(rng, kind: str, name: str, p: np.ndarray, p0: np.ndarray):
    """An obstacle of `kind` around the path point p (p0: the same point at the start)."""
    if kind == "sphere":
        r = rng.uniform(0.05, 0.15)
        c = p + rng.uniform(0, 0.5 * r) * _unit(rng)
        return Sphere(name=name, center=_round(c), radius=round(r, 4))
    if kind == "box":
        size = rng.uniform(0.05, 0.3, 3)
        c = p + rng.uniform(0, 0.25 * size.min()) * _unit(rng)
        rpy = rng.uniform(-math.pi, math.pi, 3)
        return Box(name=name, center=_round(c), size=_round(size), rpy=_round(rpy))
    # A half-space whose free side faces where the point came from: p0 free, p inside.
    n = p0 - p
    n = n / max(np.linalg.norm(n), 1e-9) + rng.normal(0, 0.3, 3)
    n /= np.linalg.norm(n)
    point = p + rng.uniform(0.02, 0.1) * n
    return Plane(name=name, point=_round(point), normal=_round(n))


def _round(x) -> list[float]:
    return [round(float(v), 5) for v in x]


def draw_scene(rng, robot, motion: Motion, params: GeneratorParams) -> list:
    """1–3 obstacles (sphere, box or plane), each on the reference path at a random time of the
    motion's last 70 %, at a random moving body."""
    trajectory = minimum_jerk_trajectory(
        initial=motion.initial, waypoints=motion.waypoints, durations=motion.durations
    )
    end = float(sum(motion.durations))
    context = robot.plant.CreateDefaultContext()
    start_points = _path_points(robot, context, np.asarray(motion.initial))
    obstacles = []
    for k in range(int(rng.choice([1, 2, 3], p=[0.6, 0.3, 0.1]))):
        t = rng.uniform(0.3, 1.0) * end
        points = _path_points(robot, context, trajectory.value(t)[:, 0])
        j = int(rng.integers(len(points)))
        kind = str(rng.choice(["sphere", "box", "plane"]))
        obstacles.append(draw_obstacle(rng, kind, f"{kind}_{k}", points[j], start_points[j]))
    return obstacles


def _near_base(obstacle, params: GeneratorParams) -> bool:
    """Whether an obstacle comes within base_clearance of the base's axis segment (the base is
    welded to the world and never measured: an obstacle there would not be seen)."""
    a, b = np.zeros(3), np.array([0.0, 0.0, params.base_height])
    if isinstance(obstacle, Plane):
        n = obstacle.unit_normal()
        return min((a - obstacle.point) @ n, (b - obstacle.point) @ n) < params.base_clearance
    c = np.asarray(obstacle.center)
    s = np.clip(c[2], a[2], b[2])
    gap = np.linalg.norm(c - np.array([0.0, 0.0, s]))
    size = obstacle.radius if isinstance(obstacle, Sphere) else np.linalg.norm(obstacle.size) / 2
    return gap - size < params.base_clearance


def reject_reason(candidate: Scenario, params: GeneratorParams) -> str | None:
    """Why a candidate fails the kinematic checks (one of REASONS), or None if it passes."""
    if any(_near_base(o, params) for o in candidate.scene.obstacles):
        return BASE
    clearance = make_model(candidate).clearance
    motion = candidate.motion
    if not clearance.distance(motion.initial) > candidate.threshold + params.start_margin:
        return START
    trajectory = minimum_jerk_trajectory(
        initial=motion.initial, waypoints=motion.waypoints, durations=motion.durations
    )
    times = np.arange(0.0, sum(motion.durations) + params.path_step, params.path_step)
    deepest, _ = clearance.min_along(np.array([trajectory.value(t)[:, 0] for t in times]))
    return None if deepest < -params.penetration else MISS


def generate(template: Scenario, index: int, params: GeneratorParams) -> Generated:
    """Scenario `index` of the campaign: the template's robot, control, braking and predictor
    with a random motion and obstacles (see the module)."""
    rng = rng_for(params.seed, index)
    robot = make_model(template).robot
    dropped: Counter = Counter()
    for attempt in range(1, params.max_attempts + 1):
        motion = draw_motion(rng, robot.limits, params, template.motion)
        check_motion(
            minimum_jerk_trajectory(
                initial=motion.initial, waypoints=motion.waypoints, durations=motion.durations
            ),
            robot.limits,
        )
        scene = dataclasses.replace(
            template.scene, obstacles=draw_scene(rng, robot, motion, params)
        )
        candidate = validate_scenario(
            dataclasses.replace(
                template,
                name=f"campaign_{params.seed}_{index}",
                description=f"drake-brake campaign, seed {params.seed}, scenario {index}",
                motion=motion,
                scene=scene,
                duration=round(sum(motion.durations) + params.tail, 6),
                braking_enabled=True,  # the unguarded row turns it off, the grid's runs keep it
            )
        )
        reason = reject_reason(candidate, params)
        if reason is None:
            return Generated(
                index=index, text=scenario_to_yaml(candidate), drawn=attempt, dropped=dict(dropped)
            )
        dropped[reason] += 1
    return Generated(index=index, text=None, drawn=params.max_attempts, dropped=dict(dropped))


def generate_text(template_text: str, index: int, params: GeneratorParams) -> Generated:
    """generate() from the template's YAML text (what a worker is sent: Drake objects do not
    pickle)."""
    return generate(load_scenario(text=template_text), index, params)
