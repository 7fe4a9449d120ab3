"""Two models, not one: the bodies that make the simulated arm (the truth) differ from the safety
layer's model of it, and the payload that model carries.

The truth (`Scenario.truth`, simulated world only): a payload welded to the end-effector frame
(mass, centre of mass in that frame, principal moments along its axes), every robot link's mass
and inertia × mass_scale, and joint friction (systems/joint_friction.py, wired by the diagram).

What the safety layer is told (`Scenario.known`): the payload mass lies in [lo, hi], at the
truth's centre of mass, and the link mass scale in [lo, hi]. The safety model (diagram.make_model:
the robot the nominal and braking controllers, the braking law and the predictor compute with)
carries the *midpoints*: a payload body of (lo + hi)/2, its principal moments those of the truth
scaled by mass/truth mass (the same shape, lighter or heavier), and links scaled by the middle of
the scale's range. Why the midpoint: g(q) is linear in the payload mass (and in the scale), so
the gravity-compensation error |g_true − g_model| ≤ ½(hi − lo)·|∂g/∂m| over the whole range —
the smallest worst case any single value gives, and with it the smallest steady sag the hold's PD
term must take up (hold in systems/braking_controller.py). M(q) and g(q) stay consistent: the
payload is a body of the model's plant, so every M, C q̇, g the safety layer evaluates has it.

The ranges' corners are arms of their own (payload_plant; diagram.payload_range_plants): the
prediction covers them (prediction/payload_range.py), the hold's latch takes their torque error
(braking/latch.py), and the noise filter's process noise comes from them (StateEstimator).
Friction is not modelled by the safety layer: it only helps braking, but the law's torque box is
then not the arm's.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    ModelInstanceIndex,
    RigidBody,
    RotationalInertia,
    SpatialInertia,
)

from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import add_robot, load_defaults
from drake_brake.scenario import Known, Payload, Scenario

PAYLOAD_INSTANCE = "payload"  # model instance of the payload body (not the robot's)
PAYLOAD_BODY = "payload"
MASS_SCALE_INSTANCE = "truth_mass_scale"  # the links' mass corrections (see scale_link_masses)
PAYLOAD_VISUAL_RADIUS = 0.03  # m, the Meshcat sphere at the payload's centre of mass
PAYLOAD_COLOR = np.array([0.9, 0.5, 0.1, 1.0])  # RGBA


def ee_frame_name(scenario: Scenario) -> str:
    """The end-effector frame the payload is welded to (robot.ee_frame, or the model's default)."""
    robot = scenario.robot
    name = robot.ee_frame or load_defaults(robot.model, robot.package_paths).ee_frame
    if not name:
        raise DrakeBrakeError(
            f"robot.ee_frame: not given, and '{scenario.robot.model}' has no defaults file naming "
            "one (the payload is welded to it)"
        )
    return name


def payload_inertia(payload: Payload) -> SpatialInertia:
    """M_BBo_B of the payload body B, whose frame is the end-effector frame E."""
    I_BBcm = RotationalInertia(*(float(x) for x in payload.inertia))
    try:
        return SpatialInertia.MakeFromCentralInertia(
            mass=float(payload.mass),
            p_PScm_E=np.asarray(payload.com, dtype=float),
            I_SScm_E=I_BBcm,
        )
    except RuntimeError as e:
        raise DrakeBrakeError(f"truth.payload: not a rigid body's inertia: {e}") from e


def known_payload(scenario: Scenario) -> Payload:
    """The payload the safety model carries: the midpoint of known.payload_mass, at the truth's
    centre of mass, the truth's principal moments scaled with the mass (a point mass when the
    truth has none)."""
    return model_payload(scenario, known_payload_mass(scenario.known))


def model_payload(scenario: Scenario, mass: float) -> Payload:
    """The payload of the safety layer's models at `mass`: at the truth's centre of mass, the
    truth's principal moments scaled by mass/truth mass. Its whole spatial inertia is then
    proportional to the mass, so M, C q̇ and g of a model carrying it are affine in the mass."""
    mass = float(mass)
    truth = scenario.truth.payload
    scale = mass / truth.mass if truth.mass > 0 else 0.0
    return Payload(
        mass=mass, com=list(truth.com), inertia=[scale * float(x) for x in truth.inertia]
    )


def known_payload_mass(known: Known) -> float:
    """kg: the mass the controllers, the law and the predictor model the payload with."""
    lo, hi = known.payload_mass
    return 0.5 * (float(lo) + float(hi))


def add_payload(
    plant: MultibodyPlant,
    robot_instance: ModelInstanceIndex,
    ee_frame: str,
    payload: Payload,
    *,
    visual: bool,
) -> RigidBody | None:
    """Welds a payload body to the robot's end-effector frame (nothing for mass 0); `visual`
    adds a small sphere at its centre of mass for Meshcat. No collision geometry: the monitored
    distances are the robot's."""
    if payload.mass <= 0:
        return None
    if not plant.HasFrameNamed(ee_frame, robot_instance):
        raise DrakeBrakeError(f"robot.ee_frame: the robot model has no frame '{ee_frame}'")
    instance = plant.AddModelInstance(PAYLOAD_INSTANCE)
    body = plant.AddRigidBody(PAYLOAD_BODY, instance, payload_inertia(payload))
    plant.WeldFrames(
        plant.GetFrameByName(ee_frame, robot_instance), body.body_frame(), RigidTransform()
    )
    if visual and plant.geometry_source_is_registered():
        plant.RegisterVisualGeometry(
            body,
            RigidTransform(np.asarray(payload.com, dtype=float)),
            Sphere(PAYLOAD_VISUAL_RADIUS),
            PAYLOAD_BODY,
            PAYLOAD_COLOR,
        )
    return body


def scale_link_masses(plant: MultibodyPlant, robot_instance: ModelInstanceIndex, scale: float):
    """Every robot link's mass and inertia × scale, in the plant's defaults (so any context the
    diagram makes has them), before Finalize.

    pydrake 1.51 has no setter for a body's *default* spatial inertia (only a context's,
    RigidBody.SetSpatialInertiaInBodyFrame), so each link gets a body welded to it at its own
    frame carrying (scale − 1)·M_link — negative for scale < 1, which Drake accepts for a
    welded body when told to skip the validity check; the composite, scale·M_link, is valid.
    M(q), C(q, q̇)q̇ and g(q) are linear in the spatial inertias, so they come out exactly
    scale × the model's (tested). Reflected rotor inertia, if a model had any, is not scaled."""
    if scale == 1.0:
        return
    instance = plant.AddModelInstance(MASS_SCALE_INSTANCE)
    for index in list(plant.GetBodyIndices(robot_instance)):
        link = plant.get_body(index)
        M = link.default_spatial_inertia()
        if M.get_mass() == 0:
            continue
        correction = SpatialInertia(
            mass=(scale - 1.0) * M.get_mass(),
            p_PScm_E=M.get_com(),
            G_SP_E=M.get_unit_inertia(),
            skip_validity_check=True,
        )
        body = plant.AddRigidBody(f"{link.name()}_mass_scale", instance, correction)
        plant.WeldFrames(link.body_frame(), body.body_frame(), RigidTransform())


def truth_hook(scenario: Scenario):
    """add_world's before_finalize for the simulated world: mass scale, then the payload."""
    truth = scenario.truth
    if truth.mass_scale == 1.0 and truth.payload.mass == 0:
        return None
    ee_frame = ee_frame_name(scenario) if truth.payload.mass > 0 else ""

    def hook(plant: MultibodyPlant, instance: ModelInstanceIndex) -> None:
        scale_link_masses(plant, instance, truth.mass_scale)
        add_payload(plant, instance, ee_frame, truth.payload, visual=True)

    return hook


def model_hook(scenario: Scenario):
    """add_world's before_finalize for the safety model: the payload it is told of, and the
    midpoint of the mass scale it is told of."""
    return payload_hook(
        scenario, known_payload_mass(scenario.known), known_mass_scale(scenario.known)
    )


def known_mass_scale(known: Known) -> float:
    """The link mass scale the safety model carries: the midpoint of known.mass_scale."""
    lo, hi = known.mass_scale
    return 0.5 * (float(lo) + float(hi))


def payload_hook(scenario: Scenario, mass: float, scale: float = 1.0):
    """A before_finalize that scales the links by `scale` and welds model_payload(scenario,
    mass) (None when there is nothing to do)."""
    payload = model_payload(scenario, mass)
    if payload.mass == 0 and scale == 1.0:
        return None
    ee_frame = ee_frame_name(scenario) if payload.mass > 0 else ""

    def hook(plant: MultibodyPlant, instance: ModelInstanceIndex) -> None:
        scale_link_masses(plant, instance, scale)
        add_payload(plant, instance, ee_frame, payload, visual=False)

    return hook


def payload_plant(scenario: Scenario, mass: float, scale: float = 1.0) -> MultibodyPlant:
    """A finalized continuous plant of the scenario's robot, its links' masses and inertias ×
    `scale`, carrying model_payload(scenario, mass), without SceneGraph or obstacles: for its
    dynamics only (prediction/payload_range.py predicts the arms at the corners of the declared
    ranges with it). The scene's directives are not added (they weld obstacles, which carry no
    mass of the arm)."""
    plant = MultibodyPlant(time_step=0.0)
    instance = add_robot(
        plant,
        model=scenario.robot.model,
        base_frame=scenario.robot.base_frame,
        package_paths=scenario.robot.package_paths,
    )
    hook = payload_hook(scenario, mass, scale)
    if hook is not None:
        hook(plant, instance)
    plant.Finalize()
    return plant
