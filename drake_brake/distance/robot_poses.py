"""RobotPoses: the robot's collision geometries posed from q by the compiled chain kernel
(kernel/chain.py's forward kinematics, frame_poses_into), in one call.

Clearance.distance needs every robot geometry's pose for its pairs' lower bounds and coal, and
SceneGraph only for the pairs it measures (spheres); read from SceneGraph, each configuration
would cost a pose update and a call per geometry. Checked against SceneGraph's poses when built;
None (SceneGraph poses them) for a plant the chain does not model or a pose it gets wrong.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import GeometryId, SceneGraphInspector
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.errors import DrakeBrakeError
from drake_brake.kernel.chain import (
    KernelUnsupported,
    body_groups,
    chain_from_plant,
    frame_poses_into,
    workspace,
)

TOLERANCE = 1e-9  # m (and rotation entries): SceneGraph's poses against the kernel's
STATES = 8  # random configurations checked when built


class RobotPoses:
    """X_WG (3×4) of fixed robot geometries from q (see the module)."""

    def __init__(self, chain, body: np.ndarray, X_CG: np.ndarray):
        self._arrays = (chain.parent, chain.X_PF, chain.axis, chain.X_MC)
        self._body, self._X_CG = body, X_CG
        self._w = workspace(chain)
        self.n = chain.n

    def into(self, q, out: np.ndarray) -> None:
        """out (G, 3, 4): each geometry's X_WG at q (n,); NaN where q is not finite."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n,):
            raise DrakeBrakeError(f"RobotPoses: q must have shape ({self.n},), got {q.shape}")
        frame_poses_into(*self._arrays, q, self._body, self._X_CG, self._w, out)


def robot_poses(
    plant: MultibodyPlant,
    plant_context,
    query_object,
    inspector: SceneGraphInspector,
    geometries: list[GeometryId],
) -> RobotPoses | None:
    """RobotPoses of `geometries` (on the plant's bodies), or None where the chain kernel does
    not model the plant (a joint it lacks, more than the robot's positions) or its poses differ
    from SceneGraph's by more than TOLERANCE at STATES random configurations. The plant's
    positions in `plant_context` are as they were after."""
    try:
        chain = chain_from_plant(plant)
        group = body_groups(plant)
    except KernelUnsupported:
        return None
    if plant.num_positions() != chain.n:
        return None
    body = np.array(
        [group[plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index()] for g in geometries],
        dtype=np.int64,
    )
    # X_CG = X_WC⁻¹ X_WG at any q (here the plant's default): the chain's body frames C.
    q0 = plant.GetPositions(plant_context)
    identity = np.tile(np.eye(3, 4), (len(geometries), 1, 1))
    X_WC = np.empty_like(identity)
    frame_poses_into(
        chain.parent, chain.X_PF, chain.axis, chain.X_MC, q0, body, identity, workspace(chain),
        X_WC,
    )  # fmt: skip
    X_CG = np.empty_like(identity)
    for f, g in enumerate(geometries):
        X_WG = query_object.GetPoseInWorld(g).GetAsMatrix34()
        R, p = X_WC[f, :, :3], X_WC[f, :, 3]
        X_CG[f, :, :3] = R.T @ X_WG[:, :3]
        X_CG[f, :, 3] = R.T @ (X_WG[:, 3] - p)
    poses = RobotPoses(chain, body, X_CG)
    agrees = _agrees(poses, plant, plant_context, query_object, geometries)
    plant.SetPositions(plant_context, q0)
    return poses if agrees else None


def _agrees(poses, plant, plant_context, query_object, geometries) -> bool:
    """Whether the kernel's poses are SceneGraph's to TOLERANCE at STATES random q."""
    lower = np.clip(plant.GetPositionLowerLimits(), -math.pi, math.pi)
    upper = np.clip(plant.GetPositionUpperLimits(), -math.pi, math.pi)
    rng = np.random.default_rng(0)
    out = np.empty((len(geometries), 3, 4))
    for _ in range(STATES):
        q = rng.uniform(lower, upper)
        plant.SetPositions(plant_context, q)
        poses.into(q, out)
        for f, g in enumerate(geometries):
            error = np.max(np.abs(out[f] - query_object.GetPoseInWorld(g).GetAsMatrix34()))
            if not error <= TOLERANCE:  # NaN fails too
                return False
    return True
