"""NominalController: the arm's normal motion, joint-space waypoints tracked by computed torque,
assembled from Drake's parts (TrajectorySource, InverseDynamicsController, Saturation,
ZeroOrderHold)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Saturation, TrajectorySource, ZeroOrderHold

from drake_brake.checks import check_control_period
from drake_brake.errors import DrakeBrakeError
from drake_brake.motion import (
    check_motion,
    joint_names,
    minimum_jerk_trajectory,
    motion_end_time,
    peak_velocity,
)
from drake_brake.robot import JointLimits


def _check_gains(control_period, frequency, damping_ratio, effort_scale) -> None:
    check_control_period(control_period)
    # The ZOH-sampled loop stays well damped while ω·dt is small; 0.5 leaves margin.
    if not (np.isfinite(frequency) and 0.0 < frequency * control_period <= 0.5):
        raise DrakeBrakeError(
            f"motion.frequency must be in (0, {0.5 / control_period:.4g}] rad/s "
            f"(≤ 0.5 / control_period), got {frequency}"
        )
    if not (np.isfinite(damping_ratio) and damping_ratio > 0.0):
        raise DrakeBrakeError(f"motion.damping_ratio must be > 0, got {damping_ratio}")
    if not (np.isfinite(effort_scale) and 0.0 < effort_scale <= 1.0):
        raise DrakeBrakeError(f"motion.effort_scale must be in (0, 1], got {effort_scale}")


def _checked_trajectory(plant, limits, initial, waypoints, durations):
    """The motion as a trajectory, checked against the arm's joint count and limits."""
    n = plant.num_positions()
    if len(initial) != n:
        raise DrakeBrakeError(
            f"motion.initial needs {n} joint angles (rad), one per joint, got {len(initial)}"
        )
    trajectory = minimum_jerk_trajectory(initial=initial, waypoints=waypoints, durations=durations)
    if trajectory.rows() != n:
        raise DrakeBrakeError(f"motion: needs {n} joint angles per point, got {trajectory.rows()}")
    check_motion(trajectory, limits, joint_names(plant))
    return trajectory


class NominalController(Diagram):
    """Computed-torque tracking of a minimum-jerk motion, sampled and held at the control rate:
    τ = M(q)(q̈_d + K_p e + K_d ė) + C q̇ + g, clipped to ±effort_scale·τ_max, with e = q_d − q.

    .. pydrake_system::

        name: NominalController
        input_ports:
        - state
        output_ports:
        - actuation

    ``state`` is the plant's [q; v]; ``actuation`` the joint torques. Inside::

        TrajectorySource [q_d; q̇_d; q̈_d] ─> Demultiplexer ─┬─ [q_d; q̇_d] ─> desired_state
                                                           └─ q̈_d ───────> desired_acceleration
        state ─> InverseDynamicsController.estimated_state
        InverseDynamicsController ─> Saturation ─> ZeroOrderHold ─> actuation

    The gains (K_p = ω², K_i = 0, K_d = 2ζω) place every joint's error dynamics at natural
    frequency ``frequency`` (rad/s) with ``damping_ratio``. The ZeroOrderHold samples the torque
    every ``control_period`` from t = 0 and holds it until the next tick. Before the first tick it
    outputs zero (a logger's sample at t = 0 is published before the t = 0 update), unless
    latch() has set it.

    ``plant`` is the controller's model of the arm: a finalized MultibodyPlant whose positions
    and velocities are the arm's only (it is referenced, not copied: it must outlive this).
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        initial: Sequence[float],
        waypoints: Sequence[Sequence[float]],
        durations: Sequence[float],
        control_period: float = 0.001,
        frequency: float = 30.0,
        damping_ratio: float = 1.0,
        effort_scale: float = 1.0,
    ):
        super().__init__()
        _check_gains(control_period, frequency, damping_ratio, effort_scale)
        n = plant.num_positions()
        limits = JointLimits.from_plant(plant)
        self.trajectory = _checked_trajectory(plant, limits, initial, waypoints, durations)
        self.end_time = motion_end_time(self.trajectory)
        self.kp = frequency**2
        self.kd = 2.0 * damping_ratio * frequency
        self.tau_limit = effort_scale * limits.effort
        self._plant = plant  # the InverseDynamicsController only references it
        self._build(n, control_period)

    def _build(self, n: int, control_period: float) -> None:
        builder = DiagramBuilder()
        # Past the trajectory's end: the value is clamped (the hold), the derivatives are zero.
        source = builder.AddNamedSystem(
            "desired", TrajectorySource(self.trajectory, output_derivative_order=2)
        )
        split = builder.AddNamedSystem("split", Demultiplexer(output_ports_sizes=[2 * n, n]))
        inverse_dynamics = builder.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamicsController(
                self._plant,
                kp=np.full(n, self.kp),
                ki=np.zeros(n),
                kd=np.full(n, self.kd),
                has_reference_acceleration=True,
            ),
        )
        clip = builder.AddNamedSystem("clip", Saturation(-self.tau_limit, self.tau_limit))
        hold = builder.AddNamedSystem("hold", ZeroOrderHold(control_period, n))
        self._clip, self._hold = clip, hold
        builder.Connect(source.get_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(0), inverse_dynamics.get_input_port_desired_state())
        builder.Connect(
            split.get_output_port(1), inverse_dynamics.get_input_port_desired_acceleration()
        )
        builder.Connect(inverse_dynamics.get_output_port_generalized_force(), clip.get_input_port())
        builder.Connect(clip.get_output_port(), hold.get_input_port())
        builder.ExportInput(inverse_dynamics.get_input_port_estimated_state(), "state")
        builder.ExportOutput(hold.get_output_port(), "actuation")
        builder.BuildInto(self)

    def latch(self, context) -> None:
        """Sets the held torque to the one computed now (from `context`'s time and state input),
        as the tick at this time will: call it once the plant's initial state is set, before
        Simulator.Initialize, so that a logger's sample at t = 0 shows the torque held over the
        first period rather than the ZeroOrderHold's initial zero. `context` is this system's."""
        tau = self._clip.get_output_port().Eval(self.GetSubsystemContext(self._clip, context))
        self._hold.SetVectorState(self.GetMutableSubsystemContext(self._hold, context), tau)

    def peak_velocity(self) -> np.ndarray:
        """Largest |q̇_d| per joint over the motion, rad/s."""
        return peak_velocity(self.trajectory)
