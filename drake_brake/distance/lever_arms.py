"""Lever arms: how far moving one joint can move the robot's monitored geometry.

r_j (m/rad; m/m for a prismatic joint) bounds, in every configuration, how far a point of the
monitored geometry moves when joint j alone moves by dq_j: by at most r_j·|dq_j|. A revolute
joint moves a point at distance ρ from its axis along an arc of length ρ·|dq_j|; r_j bounds ρ
over the points outboard of j from the chain's fixed offsets (the triangle inequality at every
joint, each joint's origin a point of both bodies it connects, plus each geometry's bounding
radius), not from the joint's own rotation, which keeps ρ. A prismatic joint moves every
outboard point by |dq_j|. Moving several joints, the displacements add (triangle inequality),
so a joint-space path moves no point further than Σ_j r_j·∫|q̇_j| (travel.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pydrake.geometry import GeometryId, SceneGraphInspector
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_brake.distance.shapes import bounding_radius
from drake_brake.errors import DrakeBrakeError


def _point_to_line(p: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> float:
    """Distance from p to the line through origin along the unit vector axis, m."""
    r = p - origin
    return float(np.linalg.norm(r - (r @ axis) * axis))


def _joint_offsets(joint) -> tuple[np.ndarray, np.ndarray, float]:
    """(p_P, p_C, stroke): a point of the joint in its parent's frame and in its child's, that
    coincide in every configuration up to `stroke` (a prismatic joint's largest travel)."""
    X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
    X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
    kind = joint.type_name()
    if kind == "weld":
        return (X_PF @ joint.X_FM() @ X_CM.inverse()).translation(), np.zeros(3), 0.0
    if kind == "revolute":
        return X_PF.translation(), X_CM.translation(), 0.0
    if kind == "prismatic":
        limits = (float(joint.position_lower_limits()[0]), float(joint.position_upper_limits()[0]))
        stroke = max(abs(limits[0]), abs(limits[1]))
        if math.isfinite(stroke):
            return X_PF.translation(), X_CM.translation(), stroke
        raise DrakeBrakeError(
            f"lever arms: prismatic joint '{joint.name()}' needs finite position limits, got "
            f"{limits} (they bound how far the geometry outboard of it can be)"
        )
    raise DrakeBrakeError(
        f"lever arms: joint '{joint.name()}' is {kind}; the motion bound allows revolute, "
        "prismatic and weld joints"
    )


class _Reach:
    """How far the monitored geometry outboard of a body can be from a point or a line fixed in
    that body, in any configuration: the triangle inequality at every joint of the chain (each
    joint's origin a point of both bodies it connects) plus each geometry's bounding radius.
    -inf when nothing monitored lies outboard."""

    def __init__(self, plant: MultibodyPlant, instance: ModelInstanceIndex, geometries: dict):
        self.children: dict = {}
        for index in plant.GetJointIndices(instance):
            joint = plant.get_joint(index)
            self.children.setdefault(joint.parent_body().index(), []).append(joint)
        self.geometries = geometries  # body index -> [(centre in the body's frame, radius)]

    def from_point(self, body, p: np.ndarray) -> float:
        reach = -math.inf
        for centre, radius in self.geometries.get(body.index(), ()):
            reach = max(reach, float(np.linalg.norm(p - centre)) + radius)
        for joint in self.children.get(body.index(), ()):
            p_P, p_C, stroke = _joint_offsets(joint)
            beyond = self.from_point(joint.child_body(), p_C)
            reach = max(reach, float(np.linalg.norm(p - p_P)) + stroke + beyond)
        return reach

    def from_line(self, body, origin: np.ndarray, axis: np.ndarray) -> float:
        reach = -math.inf
        for centre, radius in self.geometries.get(body.index(), ()):
            reach = max(reach, _point_to_line(centre, origin, axis) + radius)
        for joint in self.children.get(body.index(), ()):
            p_P, p_C, stroke = _joint_offsets(joint)
            beyond = self.from_point(joint.child_body(), p_C)
            reach = max(reach, _point_to_line(p_P, origin, axis) + stroke + beyond)
        return reach


def lever_arms(
    plant: MultibodyPlant,
    instance: ModelInstanceIndex,
    inspector: SceneGraphInspector,
    geometries: Sequence[GeometryId],
) -> np.ndarray:
    """r, one per position of `instance` (the module): moving joint j alone by dq_j moves no
    point of `geometries` by more than r_j·|dq_j|, in any configuration."""
    by_body: dict = {}
    for g in geometries:
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
        radius = bounding_radius(inspector.GetShape(g))
        if not math.isfinite(radius):
            raise DrakeBrakeError(
                f"lever arms: robot geometry '{inspector.GetName(g)}' "
                f"({type(inspector.GetShape(g)).__name__}) is unbounded: the motion between "
                "prediction samples cannot be bounded; use a bounded shape"
            )
        centre = inspector.GetPoseInFrame(g).translation()
        by_body.setdefault(body.index(), []).append((centre, radius))
    reach = _Reach(plant, instance, by_body)
    everywhere = np.arange(plant.num_positions(), dtype=float)
    local = {int(k): i for i, k in enumerate(plant.GetPositionsFromArray(instance, everywhere))}
    r = np.zeros(plant.num_positions(instance))
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        if joint.num_positions() == 0:
            continue
        p_P, p_C, _ = _joint_offsets(joint)  # refuses joints it cannot bound
        i = local[joint.position_start()]
        if joint.type_name() == "prismatic":
            r[i] = 1.0 if reach.from_point(joint.child_body(), p_C) > -math.inf else 0.0
            continue
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        axis = X_CM.rotation().matrix() @ joint.revolute_axis()
        r[i] = max(reach.from_line(joint.child_body(), p_C, axis), 0.0)
    return r
