"""TorqueSwitch: nominal torque until the trigger fires, braking torque from then on."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem

from drake_brake.errors import DrakeBrakeError


class TorqueSwitch(LeafSystem):
    """Passes ``nominal_actuation`` while ``fired`` ≤ 0.5, ``braking_actuation`` once it is > 0.5.

    .. pydrake_system::

        name: TorqueSwitch
        input_ports:
        - nominal_actuation
        - braking_actuation
        - fired
        output_ports:
        - actuation

    Stateless (direct feedthrough): the latch is the BrakingTrigger's. A NaN ``fired`` selects
    braking (only a definite "not fired" lets the nominal torque through).
    """

    def __init__(self, *, n: int):
        super().__init__()
        if not (isinstance(n, int) and n > 0):
            raise DrakeBrakeError(f"torque switch: n must be an integer >= 1, got {n}")
        self._nominal = self.DeclareVectorInputPort("nominal_actuation", n)
        self._braking = self.DeclareVectorInputPort("braking_actuation", n)
        self._fired = self.DeclareVectorInputPort("fired", 1)
        # Cached until an input changes (not at every integrator stage: the inputs are held).
        inputs = {port.ticket() for port in (self._nominal, self._braking, self._fired)}
        self.DeclareVectorOutputPort("actuation", n, self._calc, prerequisites_of_calc=inputs)

    def _calc(self, context, output) -> None:
        nominal = self._fired.Eval(context)[0] <= 0.5  # False for NaN
        port = self._nominal if nominal else self._braking
        output.SetFromVector(port.Eval(context))
