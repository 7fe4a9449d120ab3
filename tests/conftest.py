"""Shared fixtures and data-sheet figures for the drake_brake tests (reach them via fixtures)."""

import re
from types import SimpleNamespace

import numpy as np
import pytest

from drake_brake.dynamics import Dynamics
from drake_brake.robot import DEFAULT_MODEL, Robot, resolve_model_path

JOINT_NAMES = [f"lwr_a{i}" for i in range(1, 8)]

# KUKA LWR 4+ data sheet (docs/lwr_model.md, with its sources), in the sheet's own units.
POSITION_LIMIT_DEG = np.array([170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0])
VELOCITY_LIMIT_DEG_S = np.array([110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0])
EFFORT_LIMIT_NM = np.array([176.0, 176.0, 100.0, 100.0, 100.0, 38.0, 38.0])

# The drive-train model's added figures (models/lwr4plus_drive.urdf; sources in docs/lwr_model.md,
# written here by hand): iiwa14 estimates "based on the DLR LWR III", rtt_lwr's Gazebo damping.
DRIVE_MODEL = "package://drake_brake_models/lwr4plus_drive.urdf"
GEAR_RATIO = np.array([160.0, 160.0, 160.0, 160.0, 100.0, 160.0, 160.0])
ROTOR_INERTIA = np.array([1.321e-4] * 5 + [4.54e-5] * 2)  # kg·m²
JOINT_DAMPING = np.array([0.2, 0.18, 0.1, 0.15, 0.12, 0.1, 0.1])  # N·m·s/rad

# Where braking starts: the brief's reference pose, then poses drawn once (fixed seed) over the
# whole joint range; every joint at its maximum velocity, with a sign pattern per state.
NOMINAL_Q = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0])


def _braking_states(count: int, seed: int = 2) -> list[tuple[np.ndarray, np.ndarray]]:
    """(q0, v0) pairs: q0 within the joint limits, v0 = ±v_max per joint."""
    q_max = np.deg2rad(POSITION_LIMIT_DEG)
    v_max = np.deg2rad(VELOCITY_LIMIT_DEG_S)
    rng = np.random.default_rng(seed)
    states = [(NOMINAL_Q.copy(), v_max.copy())]
    while len(states) < count:
        q0 = rng.uniform(-q_max, q_max)
        states.append((q0, rng.choice([-1.0, 1.0], size=7) * v_max))
    return states


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.load()


@pytest.fixture(scope="module")
def dynamics(robot) -> Dynamics:
    return Dynamics(robot.plant)


# Tests parametrize over range(N_BRAKING_STATES) and take the state from `braking_states`.
N_BRAKING_STATES = 4


@pytest.fixture(scope="session")
def braking_states() -> list[tuple[np.ndarray, np.ndarray]]:
    return _braking_states(N_BRAKING_STATES)


@pytest.fixture(scope="module")
def drive_robot() -> Robot:
    return Robot.load(model=DRIVE_MODEL)


@pytest.fixture(scope="session")
def drive_train() -> SimpleNamespace:
    return SimpleNamespace(
        model=DRIVE_MODEL,
        gear_ratio=GEAR_RATIO,
        rotor_inertia=ROTOR_INERTIA,
        damping=JOINT_DAMPING,
    )


@pytest.fixture(scope="session")
def data_sheet() -> SimpleNamespace:
    return SimpleNamespace(
        joint_names=JOINT_NAMES,
        position_limit_deg=POSITION_LIMIT_DEG,
        velocity_limit_deg_s=VELOCITY_LIMIT_DEG_S,
        effort_limit_nm=EFFORT_LIMIT_NM,
    )


def _six_joint_lwr(folder) -> str:
    """The LWR with its last joint welded (6 joints), written with its own defaults file."""
    text = resolve_model_path(DEFAULT_MODEL).read_text()
    text = text.replace('<robot name="lwr4plus">', '<robot name="lwr6">')
    text = text.replace(
        '<joint name="lwr_a7" type="revolute">', '<joint name="lwr_a7" type="fixed">'
    )
    text = re.sub(
        r'<transmission name="lwr_a7_transmission">.*?</transmission>', "", text, flags=re.S
    )
    model = folder / "lwr6.urdf"
    model.write_text(text)
    (folder / "lwr6.robot.yaml").write_text(
        "base_frame: lwr_link_0\nee_frame: lwr_flange\n"
        "damping: [46.0, 76.0, 14.0, 16.0, 0.3, 0.14]\npose: [0.0, 0.5, 0.0, -1.2, 0.0, 0.8]\n"
    )
    return str(model)


@pytest.fixture
def lwr6():
    """A second robot for the tests: `lwr6(folder)` writes the LWR with its last joint welded
    (6 joints) and its defaults file there, and returns the model's path."""
    return _six_joint_lwr


@pytest.fixture(scope="session")
def obstacle_clearance():
    """A function: obstacles -> (World, Clearance) of the data-sheet LWR among them, in the
    safety layer's world (robot–obstacle pairs kept). Keywords: `bodies` (the monitored ones),
    `extra` (a before_finalize hook: geometry of its own) and `compiled`, the Clearance's."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_brake.distance import Clearance
    from drake_brake.scene import add_world

    def build(obstacles, *, bodies=None, extra=None, compiled=True):
        builder = DiagramBuilder()
        w = add_world(
            builder, model=DEFAULT_MODEL, base_frame="", obstacles=obstacles, robot_pushed=True,
            before_finalize=extra,
        )  # fmt: skip
        clearance = Clearance(
            diagram=builder.Build(),
            plant=w.plant,
            scene_graph=w.scene_graph,
            robot_instance=w.robot_instance,
            bodies=bodies,
            compiled=compiled,
        )
        return w, clearance

    return build


@pytest.fixture(scope="session")
def random_states():
    """states(robot, count, seed=0): (q, v) pairs within the joint limits, v from 5 % to 100 %
    of the velocity limits (the compiled kernels' tests against their references)."""

    def states(robot, count, seed=0):
        rng = np.random.default_rng(seed)
        lim = robot.limits
        return [
            (
                rng.uniform(lim.position_lower, lim.position_upper),
                rng.uniform(-1.0, 1.0, robot.n) * lim.velocity * rng.uniform(0.05, 1.0),
            )
            for _ in range(count)
        ]

    return states
