"""An arm's joints as the safety layer needs them, from a model written for something else:
every moving joint a revolute joint with an actuator.

- Joints named in the defaults file's `locked_joints` ({name: position}, rad or m) are welded at
  that position (a gripper's fingers, a mimic joint): Drake's coupler constraints of the
  model's <mimic> elements go with them.
- A URDF gives a joint an actuator only through a <transmission>. A revolute joint without one
  gets an actuator here, its effort limit from the defaults file's `effort_limits`
  ({name: N·m}) or else the URDF's own <limit effort=...>.
- Any other moving joint is refused with a message that names it and the line to add.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, PrismaticJoint, RevoluteJoint

from drake_brake.errors import DrakeBrakeError


def _joints(plant: MultibodyPlant, instance: ModelInstanceIndex):
    return [plant.get_joint(j) for j in plant.GetJointIndices(instance)]


def _actuated(plant: MultibodyPlant, instance: ModelInstanceIndex) -> dict:
    """Joint index → its actuator (GetJointActuatorIndices(instance) is empty before Finalize)."""
    actuators = (plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices())
    return {a.joint().index(): a for a in actuators if a.model_instance() == instance}


def urdf_joints(text: str) -> dict[str, dict]:
    """Per joint of a URDF text: its `effort` limit (N·m or N; None if not given) and the joint
    it `mimic`s (None)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return {}  # Drake's parser names what is wrong with the file
    out = {}
    for joint in root.iter("joint"):
        limit, mimic = joint.find("limit"), joint.find("mimic")
        effort = limit.get("effort") if limit is not None else None
        try:
            effort = float(effort) if effort is not None else None
        except ValueError:
            effort = None
        out[joint.get("name", "")] = {
            "effort": effort,
            "mimic": mimic.get("joint") if mimic is not None else None,
        }
    return out


def _lock_fix(name: str, defaults_file: str, position: float = 0.0) -> str:
    return f"lock it in {defaults_file}: `locked_joints: {{{name}: {position:g}}}`"


def lock_joints(
    plant: MultibodyPlant,
    instance: ModelInstanceIndex,
    locked: Mapping[str, float],
    *,
    mimics: Mapping[str, str],
    defaults_file: str,
) -> None:
    """Welds each joint of `locked` at its position (unfinalized plant); `mimics`: follower →
    leader, the model's <mimic> elements (their coupler constraints are removed)."""
    for follower, leader in mimics.items():
        if follower not in locked and plant.HasJointNamed(follower, instance):
            raise DrakeBrakeError(
                f"robot model: joint '{follower}' follows '{leader}' (<mimic>); the safety layer "
                f"brakes independent joints: {_lock_fix(follower, defaults_file)}"
            )
    if not locked:
        return
    joints = []
    for name, position in locked.items():
        if not plant.HasJointNamed(name, instance):
            names = ", ".join(j.name() for j in _joints(plant, instance) if j.num_positions())
            raise DrakeBrakeError(
                f"{defaults_file}: locked_joints names '{name}', which the model has no joint "
                f"of; its moving joints: {names}"
            )
        joint = plant.GetJointByName(name, instance)
        lo, hi = joint.position_lower_limits(), joint.position_upper_limits()
        if not isinstance(joint, RevoluteJoint | PrismaticJoint):
            raise DrakeBrakeError(
                f"{defaults_file}: locked_joints: '{name}' is a {joint.type_name()} joint; only "
                "revolute and prismatic joints can be locked at a position"
            )
        if not (math.isfinite(position) and lo[0] - 1e-9 <= position <= hi[0] + 1e-9):
            raise DrakeBrakeError(
                f"{defaults_file}: locked_joints: {name}: {position} is outside its limits "
                f"[{lo[0]:g}, {hi[0]:g}]"
            )
        joints.append((joint, position))
    # Drake removes a joint only from a plant without constraints: those of the model are its
    # mimic couplers, whose followers are all locked (checked above).
    couplers = sum(plant.HasJointNamed(f, instance) for f in mimics)
    if plant.num_constraints() != couplers:
        raise DrakeBrakeError(
            f"robot model: its plant holds {plant.num_constraints()} constraints, its <mimic> "
            f"elements {couplers}: joints can be locked only before other constraints are added"
        )
    for constraint in plant.GetConstraintIds():
        plant.RemoveConstraint(constraint)
    actuators = _actuated(plant, instance)
    for joint, position in joints:
        if joint.index() in actuators:
            plant.RemoveJointActuator(actuators[joint.index()])
        F, M = joint.frame_on_parent(), joint.frame_on_child()
        if isinstance(joint, RevoluteJoint):
            X_FM = RigidTransform(RotationMatrix(AngleAxis(position, joint.revolute_axis())))
        else:
            X_FM = RigidTransform(np.asarray(joint.translation_axis()) * position)
        plant.RemoveJoint(joint)
        plant.WeldFrames(F, M, X_FM)


def add_actuators(
    plant: MultibodyPlant,
    instance: ModelInstanceIndex,
    *,
    urdf: Mapping[str, dict],
    effort_limits: Mapping[str, float],
    defaults_file: str,
) -> None:
    """Gives each revolute joint without an actuator one (the module's docstring) and refuses
    every other moving joint, naming it and the fix."""
    actuated = _actuated(plant, instance)
    for name, effort in effort_limits.items():
        if not plant.HasJointNamed(name, instance):
            raise DrakeBrakeError(
                f"{defaults_file}: effort_limits names '{name}', which the model has no joint of"
            )
        if plant.GetJointByName(name, instance).index() in actuated:
            raise DrakeBrakeError(
                f"{defaults_file}: effort_limits: '{name}' has an actuator (a <transmission>) "
                "with the model's own effort limit; give effort_limits only for joints without one"
            )
        if not (math.isfinite(effort) and effort > 0):
            raise DrakeBrakeError(
                f"{defaults_file}: effort_limits: {name} must be a finite effort > 0 N·m, got "
                f"{effort}"
            )
    for joint in _joints(plant, instance):
        if joint.num_positions() == 0:
            continue
        name = joint.name()
        if not isinstance(joint, RevoluteJoint):
            raise DrakeBrakeError(
                f"robot model: joint '{name}' is a {joint.type_name()} joint; the safety layer "
                f"brakes an arm's revolute joints (rad, N·m): {_lock_fix(name, defaults_file)}"
            )
        if joint.index() in actuated:
            continue
        effort = effort_limits.get(name) or (urdf.get(name) or {}).get("effort")
        if not (effort is not None and math.isfinite(effort) and effort > 0):
            raise DrakeBrakeError(
                f"robot model: joint '{name}' has no actuator (no <transmission>) and no effort "
                f"limit: give it <limit effort=...> in the URDF, or `effort_limits: {{{name}: "
                f"N·m}}` in {defaults_file}"
            )
        plant.AddJointActuator(f"{name}_actuator", joint, effort)


def attaches_itself(plant: MultibodyPlant, instance: ModelInstanceIndex) -> bool:
    """True if the model joins one of its bodies to the world itself (a URDF link named
    `world` and a joint from it, as UR's `world_joint`)."""
    world = plant.world_body().index()
    return any(j.parent_body().index() == world for j in _joints(plant, instance))


def describe_mismatch(plant: MultibodyPlant) -> str:
    """Why a finalized plant's positions, velocities and actuators do not match one to one:
    the first joint or free body that is not a 1-dof actuated joint, and the fix."""
    actuated = {
        plant.get_joint_actuator(a).joint().index() for a in plant.GetJointActuatorIndices()
    }
    joints = [
        plant.get_joint(j) for j in plant.GetJointIndices() if plant.get_joint(j).num_positions()
    ]
    for joint in joints:  # a free base first: its joint comes last, added by Finalize
        if joint.num_positions() != 1 or joint.num_velocities() != 1:
            if joint.parent_body().index() == plant.world_body().index():
                return (
                    f"body '{joint.child_body().name()}' is free ({joint.type_name()} joint "
                    f"'{joint.name()}' to the world): weld it, `base_frame: "
                    f"{joint.child_body().name()}` in the model's defaults file (.robot.yaml)"
                )
    for joint in joints:
        if joint.num_positions() != 1 or joint.num_velocities() != 1:
            return (
                f"joint '{joint.name()}' is a {joint.type_name()} joint with "
                f"{joint.num_positions()} positions; lock it (`locked_joints` in the model's "
                "defaults file) or make it a revolute joint"
            )
        if joint.index() not in actuated:
            return (
                f"joint '{joint.name()}' ({joint.type_name()}) has no actuator: give it a "
                "<transmission> in the URDF, `effort_limits` in the model's defaults file, or "
                "lock it (`locked_joints`)"
            )
    return "its joints and actuators do not match one to one"
