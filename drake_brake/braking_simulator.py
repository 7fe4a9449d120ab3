"""The braking simulation: the reference ("truth") that predictions are measured against.

A continuous MultibodyPlant, integrated with error control, under a BrakingController that samples
the state and holds its torque every control period (zero-order hold, as on the real robot).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from drake_brake.braking import BrakingParams, make_law
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, Robot, add_robot, load_defaults
from drake_brake.systems import BrakingController


@dataclasses.dataclass
class BrakingLog:
    """One braking run, sampled at the control ticks t_k = k·period.

    tau[k] is the torque held over [t_k, t_k+1); the last row repeats the one before it.
    """

    t: np.ndarray  # (N,) s
    q: np.ndarray  # (N, n) rad
    v: np.ndarray  # (N, n) rad/s
    tau: np.ndarray  # (N, n) N·m
    ee: np.ndarray  # (N, 3) m, p_WE
    stop_index: int | None  # first tick at rest, None if the time cap came first

    @property
    def stopped(self) -> bool:
        return self.stop_index is not None

    @property
    def stop_time(self) -> float:
        """Seconds from the start of braking to rest, NaN if it never came to rest."""
        return float(self.t[self.stop_index]) if self.stopped else float("nan")

    @property
    def stop_distance(self) -> float:
        """Straight-line end-effector displacement from the start of braking to rest, m."""
        k = self.stop_index if self.stopped else -1
        return float(np.linalg.norm(self.ee[k] - self.ee[0]))


class BrakingSimulator:
    """Builds the braking diagram once; `run` simulates braking from any state on it.

    Rest: every |q̇_i| ≤ rest_velocity. After rest the run goes on for `settle` seconds, so that
    chattering at rest shows in the log. The law (`law`, built once with make_law) is evaluated and
    held every `control_period` seconds. `before_finalize(plant, instance)`, if given, adds to
    the plant before it is finalized (e.g. truth.add_payload: the law then brakes the arm and
    what it carries, knowing both exactly).
    """

    def __init__(
        self,
        params: BrakingParams,
        *,
        control_period: float = 0.001,
        model: str = DEFAULT_MODEL,
        base_frame: str = "",
        ee_frame: str = "",
        accuracy: float = 1e-8,
        rest_velocity: float = 0.01,
        settle: float = 0.05,
        max_time: float = 2.0,
        before_finalize: Callable[[MultibodyPlant, ModelInstanceIndex], None] | None = None,
    ):
        _check_run_settings(
            rest_velocity=rest_velocity, settle=settle, max_time=max_time, accuracy=accuracy
        )
        self.params = params
        self.rest_velocity = rest_velocity
        self.settle = settle
        self.max_time = max_time
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(time_step=0.0))
        instance = add_robot(plant, model=model, base_frame=base_frame)
        if before_finalize is not None:
            before_finalize(plant, instance)
        plant.Finalize()
        self.robot = Robot(plant, instance, ee_frame=ee_frame, defaults=load_defaults(model))
        self.law = make_law(
            params,
            effort_limit=self.robot.limits.effort,
            control_period=control_period,
            default_damping=self.robot.defaults.damping or None,
        )
        self.control_period = self.law.control_period
        self.controller = builder.AddSystem(BrakingController(plant=plant, law=self.law))
        builder.Connect(plant.get_state_output_port(), self.controller.GetInputPort("state"))
        builder.Connect(
            self.controller.GetOutputPort("actuation"), plant.get_actuation_input_port()
        )
        self.diagram = builder.Build()
        self._plant = plant
        self._simulator = Simulator(self.diagram)
        config = SimulatorConfig(
            integration_scheme="runge_kutta3", max_step_size=self.control_period, accuracy=accuracy
        )
        ApplySimulatorConfig(config, self._simulator)
        self._context = self._simulator.get_mutable_context()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._controller_context = self.controller.GetMyContextFromRoot(self._context)

    def run(self, q0, v0) -> BrakingLog:
        """Brakes from (q0, v0) until rest + settle, or max_time."""
        q0, v0 = self.robot.check_state(q0, v0)
        dt = self.control_period
        n = self.robot.n
        self._context.SetTime(0.0)
        self._plant.SetPositions(self._plant_context, q0)
        self._plant.SetVelocities(self._plant_context, v0)
        self._simulator.Initialize()
        steps = int(round(self.max_time / dt))
        settle_steps = int(round(self.settle / dt))
        X = np.empty((steps + 1, 2 * n))
        tau = np.empty((steps + 1, n))
        X[0] = np.concatenate([q0, v0])
        stop_index = None
        k = 0
        while k < steps:
            self._simulator.AdvanceTo((k + 1) * dt)
            # Read after the tick: the torque the controller held over [t_k, t_k+1).
            tau[k] = self._controller_context.get_discrete_state_vector().value()
            k += 1
            X[k] = self._plant.GetPositionsAndVelocities(self._plant_context)
            if stop_index is None and np.all(np.abs(X[k, n:]) <= self.rest_velocity):
                stop_index = k
            if stop_index is not None and k >= stop_index + settle_steps:
                break
        tau[k] = tau[k - 1]
        q, v = X[: k + 1, :n], X[: k + 1, n:]
        return BrakingLog(
            t=dt * np.arange(k + 1),
            q=q,
            v=v,
            tau=tau[: k + 1],
            ee=self.robot.ee_positions(q),
            stop_index=stop_index,
        )


def _check_run_settings(*, rest_velocity, settle, max_time, accuracy) -> None:
    if not rest_velocity > 0:
        raise DrakeBrakeError(f"rest_velocity must be > 0 rad/s, got {rest_velocity}")
    if not settle >= 0:
        raise DrakeBrakeError(f"settle must be ≥ 0 s, got {settle}")
    if not max_time > 0:
        raise DrakeBrakeError(f"max_time must be > 0 s, got {max_time}")
    if not 0 < accuracy < 1:
        raise DrakeBrakeError(f"accuracy must be in (0, 1), got {accuracy}")


def simulate_braking(q0, v0, params: BrakingParams | None = None, **kwargs) -> BrakingLog:
    """One braking run (builds a BrakingSimulator; reuse one for many runs)."""
    return BrakingSimulator(params or BrakingParams(), **kwargs).run(q0, v0)
