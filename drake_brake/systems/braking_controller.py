"""BrakingController: a braking law sampled and held at the control rate."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_brake.braking import BrakingLaw
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError


class BrakingController(LeafSystem):
    """Evaluates a braking law on the measured state every control period and holds the torque
    (zero-order hold, as the real robot's 1 kHz loop does).

    .. pydrake_system::

        name: BrakingController
        input_ports:
        - state
        output_ports:
        - actuation

    ``state`` is the plant's [q; v]; ``actuation`` the joint torques, |τ| ≤ limit_scale·τ_max.
    The held torque is discrete state, updated at initialization and every control period
    (law.control_period). `law` is built outside (make_law), so that the predictors can be given
    the very same object.
    """

    def __init__(self, *, plant: MultibodyPlant, law: BrakingLaw):
        super().__init__()
        self._n = plant.num_positions()
        if law.n != self._n:
            raise DrakeBrakeError(f"braking: law has {law.n} joints, plant {self._n}")
        self.law = law
        self._dynamics = Dynamics(plant)
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        torque = self.DeclareDiscreteState(self._n)
        self.DeclareStateOutputPort("actuation", torque)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=law.control_period, offset_sec=0.0, update=self._update
        )
        self.DeclareInitializationDiscreteUpdateEvent(update=self._update)

    def torque(self, x: np.ndarray) -> np.ndarray:
        """The braking torque for the state x = [q; v]."""
        q, v = x[: self._n], x[self._n :]
        M, Cv, g = self._dynamics.terms(q, v)
        return self.law(M, Cv, g, v)

    def _update(self, context, discrete_state) -> EventStatus:
        x = self._state.Eval(context)
        discrete_state.get_mutable_vector(0).SetFromVector(self.torque(x))
        return EventStatus.Succeeded()
