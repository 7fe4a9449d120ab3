"""The report's stops: every braking law from every state of the grid, in the braking simulation
(BrakingSimulator, the arm carrying the payload, the law knowing it), each beside the
time-optimal stop along the same direction (optimum.py) and split into reaction and braking.

Reaction: for reaction_time = latency + one trigger tick the arm goes on at its speed (each joint
|q̇_i|·t_r, the flange |v_flange|·t_r, its initial Cartesian speed). Braking: from then to rest,
as simulated (the braking starts from the initial state: over the short reaction the state is
taken as unchanged, as the ISO split into reaction and braking distance does). Path length: the
flange's path summed over the 1 ms samples (the straight-line displacement is in the JSON too).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_brake.braking import BrakingParams
from drake_brake.braking_simulator import BrakingSimulator
from drake_brake.report.grid import (
    ReportParams,
    extension_configuration,
    initial_velocity,
    measured_extension,
    payload,
    payload_hook,
    shoulder_tilt,
)
from drake_brake.report.optimum import optimal_stop
from drake_brake.robot import Robot, load_defaults


@dataclasses.dataclass
class StateCase:
    """One initial state of the grid (fractions of the rated values)."""

    speed: float
    payload: float
    extension: float
    direction: str
    q0: np.ndarray  # (n,) rad
    v0: np.ndarray  # (n,) rad/s
    extension_measured: float  # the flange's distance from the base's axis / the arm's reach


def path_length(points: np.ndarray) -> float:
    """m: the length of the polyline through the (N, 3) points."""
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def flange_speed(robot: Robot, q, v) -> float:
    """m/s: |J_v(q) q̇| of the end-effector frame's origin."""
    plant = robot.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    J = plant.CalcJacobianTranslationalVelocity(
        context,
        JacobianWrtVariable.kV,
        robot.ee_frame,
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    return float(np.linalg.norm(J @ v))


def _gravity(robot: Robot, q) -> np.ndarray:
    context = robot.plant.CreateDefaultContext()
    robot.plant.SetPositions(context, q)
    return robot.plant.CalcGravityGeneralizedForces(context)


def joint_damping(robot: Robot) -> np.ndarray:
    """N·m·s/rad: each joint's own viscous damping in the model."""
    plant = robot.plant
    joints = [plant.get_joint(i) for i in plant.GetJointIndices(robot.instance)]
    return np.array([float(j.default_damping()) for j in joints if j.num_velocities() == 1])


def simulators(params: ReportParams, load_fraction: float) -> dict[str, BrakingSimulator]:
    """One BrakingSimulator per law, every one carrying the same payload."""
    ee_frame = load_defaults(params.model).ee_frame
    hook = payload_hook(ee_frame, payload(params, load_fraction))
    return {
        law: BrakingSimulator(
            BrakingParams(
                controller=law, smoothing=params.smoothing, limit_scale=params.limit_scale
            ),
            model=params.model,
            control_period=params.control_period,
            before_finalize=hook,
        )
        for law in params.laws
    }


def cases(params: ReportParams, robot: Robot, load_fraction: float) -> list[StateCase]:
    grid = itertools.product(params.speeds, params.extensions, params.directions)
    tilt = shoulder_tilt(robot)
    out = []
    for speed, extension, direction in grid:
        q0 = extension_configuration(robot, extension, tilt=tilt)
        v0 = initial_velocity(robot.plant, robot, q0, speed, direction)
        measured = measured_extension(robot, q0, tilt=tilt)
        out.append(StateCase(speed, load_fraction, extension, direction, q0, v0, measured))
    return out


def reference(sim: BrakingSimulator, case: StateCase, params: ReportParams) -> dict:
    """The time-optimal stop from the case's state, in the same units as a law's row.

    Its torque box is the law's along the path (BrakingLaw.torque_limit: ±limit_scale·τ_max,
    τ_max on a joint whose weight that cannot hold, the widest over the path's poses:
    optimal_stop), widened by each joint's own viscous damping at the initial speed,
    b_i·|q̇_i(0)|, which brakes the simulated arm on top of the law's torque: the most it can add
    along a straight, decelerating stop, so the reference stays a lower bound for the simulated
    stops along the same direction.
    """
    robot = sim.robot
    widened = joint_damping(robot) * np.abs(case.v0)
    context = robot.plant.CreateDefaultContext()

    def tau_limit(poses):
        limits = []
        for q in poses:
            robot.plant.SetPositions(context, q)
            limits.append(sim.law.torque_limit(robot.plant.CalcGravityGeneralizedForces(context)))
        return np.max(limits, axis=0) + widened

    stop = optimal_stop(robot.plant, case.q0, case.v0, tau_limit, rest_velocity=sim.rest_velocity)
    if not stop.feasible:
        return {
            "optimum_time": None,
            "optimum_rest_time": None,
            "optimum_joint": None,
            "optimum_flange_path": None,
        }
    return {
        "optimum_time": stop.time,
        "optimum_rest_time": stop.rest_time,
        "optimum_joint": stop.joint_distance.tolist(),
        "optimum_flange_path": path_length(robot.ee_positions(stop.positions(case.q0))),
    }


def law_row(sim: BrakingSimulator, case: StateCase, params: ReportParams) -> dict:
    """One law's stop from the case's state: reaction, braking, total."""
    robot = sim.robot
    log = sim.run(case.q0, case.v0)
    k = log.stop_index if log.stopped else len(log.t) - 1
    t_r = params.reaction_time
    reaction_joint = np.abs(case.v0) * t_r
    reaction_flange = flange_speed(robot, case.q0, case.v0) * t_r
    braking_joint = np.abs(log.q[k] - case.q0)
    # A rest reached past a joint limit is no stop (the arm fell and swung to a turning point).
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    within = bool(np.all((log.q[: k + 1] >= lo) & (log.q[: k + 1] <= hi)))
    stopped = log.stopped and within
    # Whether the law's torque limit can hold the arm where it came to rest (else, in a
    # category-1 stop, the holding brakes must take over at once: the arm would sag again).
    tau_g = _gravity(robot, log.q[k])
    holds = bool(np.all(np.abs(tau_g) <= sim.law.torque_limit(tau_g)))
    braking_flange = path_length(log.ee[: k + 1])
    stop_time = log.stop_time if stopped else None
    return {
        "law": sim.params.controller,
        "smoothing": sim.params.smoothing,
        "stopped": stopped,
        "at_rest": log.stopped,
        "within_limits": within,
        "holds_at_rest": holds if stopped else None,
        "reaction_time": t_r,
        "reaction_joint": reaction_joint.tolist(),
        "reaction_flange": reaction_flange,
        "braking_time": stop_time,
        "braking_joint": braking_joint.tolist() if stopped else None,
        "braking_flange_path": braking_flange if stopped else None,
        "braking_flange_displacement": log.stop_distance if stopped else None,
        "stopping_time": t_r + stop_time if stopped else None,
        "stopping_joint": (reaction_joint + braking_joint).tolist() if stopped else None,
        "stopping_flange": reaction_flange + braking_flange if stopped else None,
        "max_torque_ratio": float(np.max(np.abs(log.tau[: k + 1]) / robot.limits.effort)),
    }


def case_fields(sim: BrakingSimulator, case: StateCase, params: ReportParams) -> dict:
    return {
        "speed": case.speed,
        "payload": case.payload,
        "payload_mass": case.payload * params.rated_payload,
        "extension": case.extension,
        "extension_measured": case.extension_measured,
        "direction": case.direction,
        "q0": case.q0.tolist(),
        "v0": case.v0.tolist(),
    }


def report_rows(params: ReportParams, progress=None) -> list[dict]:
    """Every law from every state of the grid, with the time-optimal reference and the ratio
    braking time / optimal time (both to the simulator's rest, max |q̇_i| ≤ 0.01 rad/s)."""
    rows = []
    for load_fraction in params.payloads:
        sims = simulators(params, load_fraction)
        first = next(iter(sims.values()))
        for case in cases(params, first.robot, load_fraction):
            shared = case_fields(first, case, params) | reference(first, case, params)
            for sim in sims.values():
                row = shared | law_row(sim, case, params)
                t_opt, t_law = row["optimum_rest_time"], row["braking_time"]
                row["ratio"] = t_law / t_opt if t_opt and t_law is not None else None
                rows.append(row)
                if progress is not None:
                    progress(row)
    return rows
