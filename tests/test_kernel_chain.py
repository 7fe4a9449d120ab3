"""The compiled rigid-body terms (drake_brake/kernel/chain.py) against Drake's (Dynamics.terms)."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.kernel.chain import (
    ChainDynamics,
    KernelUnsupported,
    chain_from_plant,
    chain_terms,
    validate,
)
from drake_brake.robot import DEFAULT_MODEL, Robot, add_robot, make_parser
from drake_brake.scenario import Payload
from drake_brake.truth import add_payload, scale_link_masses

DRIVE_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
# kg, m, kg·m²: an off-axis payload with unequal moments, so every inertia term counts.
PAYLOAD = Payload(mass=2.5, com=[0.02, -0.01, 0.06], inertia=[0.004, 0.003, 0.002])


def _payload_plant() -> MultibodyPlant:
    """The drive arm as truth.payload_plant builds it: links scaled, the payload welded to the
    end-effector frame (through the flange body, itself welded to link 7)."""
    plant = MultibodyPlant(time_step=0.0)
    instance = add_robot(plant, model=DRIVE_MODEL)
    scale_link_masses(plant, instance, 0.9)
    add_payload(plant, instance, "lwr_flange", PAYLOAD, visual=False)
    plant.Finalize()
    return plant


def _link(name: str, mass: float, xyz: str, rpy: str) -> str:
    """A URDF link with an offset, rotated inertia (products of inertia nonzero)."""
    return (
        f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/>'
        f'<mass value="{mass}"/><inertia ixx="0.03" iyy="0.02" izz="0.01" ixy="0.002" '
        f'ixz="-0.001" iyz="0.003"/></inertial></link>'
    )


def _joint(name: str, kind: str, parent: str, child: str, xyz: str, rpy: str, axis: str) -> str:
    limit = '<limit lower="-2" upper="2" effort="10" velocity="3"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{limit}'
        '<dynamics damping="0.05"/></joint>'
    )


# A tree (a trunk that forks into two branches, one of them welded to a further body in its
# middle), with skewed axes, rotated joint frames and offset centres of mass: what the LWR's
# serial chain of axis-aligned joints would not exercise.
TREE = (
    '<?xml version="1.0"?><robot name="tree"><link name="base"/>'
    + _link("trunk", 2.0, "0.01 0.02 0.1", "0.1 0.2 0.3")
    + _link("left", 1.0, "0.1 0 0", "0 0.4 0")
    + _link("left_tool", 0.5, "0 0.05 0.02", "0.3 0 0.1")
    + _link("left_tip", 0.3, "0.02 0 0.01", "0 0 0.5")
    + _link("right", 1.5, "0 -0.1 0.05", "-0.2 0 0")
    + _joint("j_trunk", "revolute", "base", "trunk", "0 0 0.2", "0.1 0 0", "0 0 1")
    + _joint("j_left", "revolute", "trunk", "left", "0.1 0.2 0.3", "0.3 -0.2 0.1", "0.6 0 0.8")
    + _joint("w_tool", "fixed", "left", "left_tool", "0.2 0 0", "0 0.5 0", "1 0 0")
    + _joint("j_tip", "revolute", "left_tool", "left_tip", "0 0.1 0", "0 0 0.7", "0 1 0")
    + _joint("j_right", "revolute", "trunk", "right", "-0.1 0 0.3", "0 0.3 0", "1 0 0")
    + "</robot>"
)


def _tree_plant() -> MultibodyPlant:
    plant = MultibodyPlant(time_step=0.0)
    (instance,) = make_parser(plant).AddModelsFromString(TREE, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    return plant


PLANTS = {
    "lwr4plus": lambda: Robot.load(model=DEFAULT_MODEL).plant,
    "lwr4plus_drive": lambda: Robot.load(model=DRIVE_MODEL).plant,
    "drive_with_payload": _payload_plant,
    "tree": _tree_plant,
}


@pytest.fixture(scope="module", params=sorted(PLANTS))
def plant(request) -> MultibodyPlant:
    return PLANTS[request.param]()


def _states(plant: MultibodyPlant, count: int, seed: int):
    rng = np.random.default_rng(seed)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for _ in range(count):
        yield rng.uniform(lower, upper), rng.uniform(-2.0, 2.0, plant.num_velocities())


def test_chain_terms_match_drake(plant):
    chain = chain_from_plant(plant)
    reference = Dynamics(plant)
    n = chain.n
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    for q, v in _states(plant, 50, seed=1):
        chain_terms(*chain.arrays, q, v, M, Cv, g)
        M_ref, Cv_ref, g_ref = reference.terms(q, v)
        np.testing.assert_allclose(M, M_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(Cv, Cv_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(g, g_ref, rtol=1e-10, atol=1e-10)


def test_the_models_have_what_the_kernel_must_get_right():
    """The drive arm brings damping and reflected inertia, the payload a body welded two welds
    away from link 7: without them the match above would prove less."""
    chain = chain_from_plant(_payload_plant())
    assert np.all(chain.damping > 0) and np.all(chain.reflected > 1.0)
    bare = chain_from_plant(Robot.load(model=DRIVE_MODEL).plant)
    assert chain.mass[-1] == pytest.approx(0.9 * bare.mass[-1] + PAYLOAD.mass)


def test_the_tree_is_read_as_a_tree():
    chain = chain_from_plant(_tree_plant())
    by_name = dict(zip(chain.names, chain.parent, strict=True))
    index = {name: k for k, name in enumerate(chain.names)}
    assert by_name == {
        "j_trunk": -1,
        "j_left": index["j_trunk"],
        "j_right": index["j_trunk"],
        "j_tip": index["j_left"],
    }
    assert chain.mass[index["j_left"]] == pytest.approx(1.5)  # left with its welded tool


def test_chain_dynamics_stands_in_for_dynamics():
    plant = _payload_plant()
    ours, reference = ChainDynamics(plant), Dynamics(plant)
    assert ours.n == reference.n
    np.testing.assert_array_equal(ours.damping, reference.damping)
    q, v = next(_states(plant, 1, seed=3))
    for mine, drakes in zip(ours.terms(q, v), reference.terms(q, v), strict=True):
        np.testing.assert_allclose(mine, drakes, rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("term", ["M", "Cv", "g"])
def test_validation_refuses_a_wrong_chain(term):
    plant = Robot.load(model=DRIVE_MODEL).plant
    chain = chain_from_plant(plant)
    validate(chain, plant)  # the right chain passes
    if term == "M":  # the reflected inertia enters M only
        wrong = dataclasses.replace(chain, reflected=chain.reflected * (1 + 1e-6))
    elif term == "Cv":  # the damping enters Cv only
        wrong = dataclasses.replace(chain, damping=chain.damping * (1 + 1e-6))
    else:  # gravity enters g only
        wrong = dataclasses.replace(chain, gravity=chain.gravity * (1 + 1e-6))
    with pytest.raises(KernelUnsupported, match=rf"chain kernel: {term} differs from Drake's"):
        validate(wrong, plant)


def test_validation_refuses_a_perturbed_mass():
    plant = Robot.load(model=DRIVE_MODEL).plant
    chain = chain_from_plant(plant)
    mass = chain.mass.copy()
    mass[3] *= 1.001
    with pytest.raises(KernelUnsupported, match="chain kernel: M differs from Drake's by"):
        validate(dataclasses.replace(chain, mass=mass), plant)


PRISMATIC = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="carriage"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1"
    ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="rail" type="prismatic"><parent link="arm"/><child link="carriage"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""


def test_a_prismatic_joint_is_refused_by_name():
    plant = MultibodyPlant(time_step=0.0)
    (instance,) = make_parser(plant).AddModelsFromString(PRISMATIC, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", instance))
    plant.Finalize()
    with pytest.raises(KernelUnsupported, match=r"joint 'rail' is a prismatic joint"):
        chain_from_plant(plant)
    with pytest.raises(KernelUnsupported, match=r"joint 'rail'"):
        ChainDynamics(plant)


def test_a_free_body_is_refused():
    """A body on no joint floats: Drake gives it a floating joint, which the kernel refuses."""
    plant = MultibodyPlant(time_step=0.0)
    make_parser(plant).AddModelsFromString(PRISMATIC.replace("prismatic", "revolute"), "urdf")
    plant.Finalize()
    with pytest.raises(KernelUnsupported, match=r"joint '.*' is a quaternion_floating joint"):
        chain_from_plant(plant)


def test_a_non_finite_state_is_refused():
    dynamics = ChainDynamics(Robot.load(model=DRIVE_MODEL).plant)
    q = np.zeros(7)
    v = np.zeros(7)
    v[2] = np.nan
    with pytest.raises(DrakeBrakeError, match="the state must be finite"):
        dynamics.terms(q, v)
    q[0] = np.inf
    with pytest.raises(DrakeBrakeError, match="the state must be finite"):
        dynamics.terms(q, np.zeros(7))


def test_a_wrong_shape_is_refused():
    """The kernel reads n entries of q and v unchecked: a short one must not reach it."""
    dynamics = ChainDynamics(Robot.load(model=DRIVE_MODEL).plant)
    with pytest.raises(DrakeBrakeError, match=r"must have shape \(7,\)"):
        dynamics.terms(np.zeros(6), np.zeros(7))


def test_rk4_step_equals_dynamics(drive_robot):
    """ChainDynamics.rk4_step (the StateEstimator's latency extrapolation with compiled: true)
    against Dynamics.rk4_step, and its refusal of a non-finite state."""
    from drake_brake.systems.state_estimator import extrapolate

    chain, drake = ChainDynamics(drive_robot.plant), Dynamics(drive_robot.plant)
    rng = np.random.default_rng(5)
    lim = drive_robot.limits
    for _ in range(10):
        x = np.concatenate(
            [rng.uniform(lim.position_lower, lim.position_upper), rng.uniform(-2, 2, 7)]
        )
        torques = rng.uniform(-1, 1, (3, 7)) * lim.effort
        np.testing.assert_allclose(
            extrapolate(chain, x, torques, 1e-3), extrapolate(drake, x, torques, 1e-3),
            rtol=1e-10, atol=1e-12,
        )  # fmt: skip
    with pytest.raises(DrakeBrakeError, match="finite"):
        chain.rk4_step(np.full(14, np.nan), np.zeros(7), 1e-3)
