"""The arm's weight against the braking torque: how far the declared world's gravity can exceed
the model's (the law's gravity_margin), and whether the declared world can be held at all.

The safety model carries the midpoints of known.payload_mass and known.mass_scale (truth.py);
the true arm may be anywhere in those ranges. g(q) is linear in every body's mass, so the true
gravity torque differs from the model's by

    g_true − g_model = Δk·g_links(q) + Δm·g_payload(q),
    |Δk| ≤ ½(k_hi − k_lo),  |Δm| ≤ ½(m_hi − m_lo),

g_links the links' gravity torque at scale 1, g_payload that of 1 kg at the payload's centre of
mass. A point mass m at P pulls on a revolute joint with axis â through O by m·((P − O) × γ)·â
(γ gravity), at most m·|γ|·|P − O|·s, s = |â × γ̂| (1 unless the axis is fixed in the world: a
vertical first joint carries no weight). |P − O| is at most the sum of the fixed distances along
the chain from O to P (each segment lies in one body: the triangle inequality), whatever q is.
`gravity_margin` sums that over the bodies: a bound on |g_true − g_model| per joint for every
configuration and every arm of the declared ranges — not a sample.

`gravity_check` gives the figures a run reports (at the run's poses) and warns of before the
run (at the motion's, motion_poses: warnings.gravity): the largest |g_i| over the model and the
corners of the declared ranges, against limit_scale·τ_max (beyond it the law takes τ_max on that
joint: BrakingLaw.torque_limit) and against τ_max (beyond it nothing holds the arm there).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RevoluteJoint, WeldJoint

from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.motion import minimum_jerk_trajectory
from drake_brake.scenario import Scenario
from drake_brake.truth import ee_frame_name, payload_plant


def _inboard_joints(plant: MultibodyPlant) -> dict:
    """{child body index: its inboard joint}."""
    joints = (plant.get_joint(j) for j in plant.GetJointIndices())
    return {joint.child_body().index(): joint for joint in joints}


def reach_bounds(plant: MultibodyPlant, body, p_BP: np.ndarray) -> dict[int, float]:
    """{velocity index of each revolute joint inboard of `body`: a bound on the distance, over
    every configuration, from a point of that joint's axis (its child frame's origin) to the
    point P fixed in `body` at p_BP}. DrakeBrakeError for a joint neither revolute nor welded
    (a prismatic joint moves its frames' origins apart by q)."""
    inboard = _inboard_joints(plant)
    context = plant.CreateDefaultContext()
    world = plant.world_body().index()
    bounds: dict[int, float] = {}
    point, length, current = np.asarray(p_BP, dtype=float), 0.0, body
    while current.index() != world:
        joint = inboard[current.index()]
        X_CM = joint.frame_on_child().CalcPoseInBodyFrame(context)
        length += float(np.linalg.norm(point - X_CM.translation()))
        if isinstance(joint, RevoluteJoint):
            bounds[joint.velocity_start()] = length
            p_FM = np.zeros(3)  # a revolute joint turns about its frames' common origin
        elif isinstance(joint, WeldJoint):
            p_FM = joint.X_FM().translation()
        else:
            raise DrakeBrakeError(
                f"robot.model: joint '{joint.name()}' is a {joint.type_name()} joint; the "
                "declared ranges' gravity bound (known.payload_mass, known.mass_scale) covers "
                "revolute and fixed joints only"
            )
        point = joint.frame_on_parent().CalcPoseInBodyFrame(context) @ p_FM
        current = joint.parent_body()
    return bounds


def axis_factors(plant: MultibodyPlant) -> np.ndarray:
    """s_i = |â_i × γ̂| for a revolute joint whose axis is fixed in the world (its parent welded
    to it), else 1: the part of a weight its joint can feel."""
    context = plant.CreateDefaultContext()
    gamma = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
    welded = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    s = np.ones(plant.num_velocities())
    norm = float(np.linalg.norm(gamma))
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        if isinstance(joint, RevoluteJoint) and joint.parent_body().index() in welded and norm:
            R_WF = joint.frame_on_parent().CalcPoseInWorld(context).rotation()
            axis = R_WF @ np.asarray(joint.revolute_axis(), dtype=float)
            s[joint.velocity_start()] = float(np.linalg.norm(np.cross(axis, gamma / norm)))
    return s


def weight_bound(plant: MultibodyPlant, masses: Sequence[tuple]) -> np.ndarray:
    """N·m per joint: a bound over every configuration of |g_i| of the point masses `masses`,
    each (kg, body, p_BP), on `plant`'s joints (reach_bounds, axis_factors)."""
    gamma = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    total = np.zeros(plant.num_velocities())
    for mass, body, p_BP in masses:
        for i, reach in reach_bounds(plant, body, p_BP).items():
            total[i] += abs(mass) * reach
    return gamma * axis_factors(plant) * total


def links_and_payload_bounds(
    plant: MultibodyPlant, ee_frame: str | None, payload_com
) -> tuple[np.ndarray, np.ndarray]:
    """(links, payload): weight_bound of every body of `plant` (the robot alone, links at scale
    1) and of 1 kg at payload_com in `ee_frame` (zeros without one)."""
    links = []
    for index in range(1, plant.num_bodies()):  # body 0 is the world
        body = plant.get_body(BodyIndex(index))
        inertia = body.default_spatial_inertia()
        if inertia.get_mass() > 0:
            links.append((inertia.get_mass(), body, inertia.get_com()))
    link_bound = weight_bound(plant, links)
    if not ee_frame:
        return link_bound, np.zeros_like(link_bound)
    frame = plant.GetFrameByName(ee_frame)
    X_BE = frame.GetFixedPoseInBodyFrame()
    p_BP = X_BE @ np.asarray(payload_com, dtype=float)
    return link_bound, weight_bound(plant, [(1.0, frame.body(), p_BP)])


def declared_gravity_margin(scenario: Scenario) -> np.ndarray | None:
    """N·m per joint: a bound over every configuration on |g_true − g_model| for any arm of
    the declared ranges (the module's docstring); None (no margin) when both ranges are single
    values: the model is then the only arm declared."""
    known = scenario.known
    half_m = 0.5 * (float(known.payload_mass[1]) - float(known.payload_mass[0]))
    half_k = 0.5 * (float(known.mass_scale[1]) - float(known.mass_scale[0]))
    if half_m == half_k == 0.0:
        return None
    plant = payload_plant(scenario, 0.0, 1.0)
    ee_frame = ee_frame_name(scenario) if half_m > 0 else None
    links, payload = links_and_payload_bounds(plant, ee_frame, scenario.truth.payload.com)
    return half_k * links + half_m * payload


@dataclasses.dataclass(frozen=True)
class GravityCheck:
    """The largest weight the declared world puts on a joint at the poses checked."""

    braking_ratio: float  # max_i |g_i| / (limit_scale·τ_max,i) over the arms and poses
    braking_joint: str  # the joint where it is reached
    effort_ratio: float  # max_i |g_i| / τ_max,i (> 1: the motors cannot hold the arm there)
    effort_joint: str

    def summary(self) -> dict:
        return {
            "braking_gravity_ratio": self.braking_ratio,
            "braking_gravity_joint": self.braking_joint,
            "effort_gravity_ratio": self.effort_ratio,
            "effort_gravity_joint": self.effort_joint,
        }


def gravity_check(
    plants: Sequence[MultibodyPlant],
    poses: np.ndarray,
    *,
    tau_limit: np.ndarray,
    effort_limit: np.ndarray,
    joint_names: Sequence[str],
) -> GravityCheck:
    """|g_i(q)| of each of `plants` (the model and the declared ranges' corners) at `poses`
    (rows q) against the law's scaled limit and against τ_max: the worst of each."""
    zero = np.zeros(len(tau_limit))
    weights = np.zeros((0, len(tau_limit)))
    for plant in plants:
        dynamics = Dynamics(plant)
        g = np.abs([dynamics.terms(q, zero)[2] for q in np.asarray(poses, dtype=float)])
        weights = np.vstack([weights, g])
    braking, effort = weights / tau_limit, weights / effort_limit
    i, j = int(np.argmax(braking.max(axis=0))), int(np.argmax(effort.max(axis=0)))
    return GravityCheck(
        braking_ratio=float(braking.max()),
        braking_joint=joint_names[i],
        effort_ratio=float(effort.max()),
        effort_joint=joint_names[j],
    )


# s: the motion's reference path is sampled this often for the check before the run.
MOTION_SAMPLE_S = 0.01


def motion_poses(motion) -> np.ndarray:
    """The motion's reference path q_d(t) (minimum-jerk segments, motion.py), every
    MOTION_SAMPLE_S s and at its end."""
    trajectory = minimum_jerk_trajectory(
        initial=motion.initial, waypoints=motion.waypoints, durations=motion.durations
    )
    end = float(sum(motion.durations))
    times = np.append(np.arange(0.0, end, MOTION_SAMPLE_S), end)
    return np.array([trajectory.value(t)[:, 0] for t in times])
