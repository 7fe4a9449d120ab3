"""BrakeRequest: brake when the trigger fired or someone outside the layer asks to."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem


class BrakeRequest(LeafSystem):
    """``braking`` is 1 when ``fired`` or ``brake`` is set (> 0.5, or NaN), 0 otherwise.

    .. pydrake_system::

        name: BrakeRequest
        input_ports:
        - fired
        - brake
        output_ports:
        - braking

    Stateless (direct feedthrough): each input latches on its own side (the trigger's state,
    the caller's). A NaN on either input reads as a request to brake: only two definite
    "no" let the nominal torque through.
    """

    def __init__(self):
        super().__init__()
        self._fired = self.DeclareVectorInputPort("fired", 1)
        self._brake = self.DeclareVectorInputPort("brake", 1)
        inputs = {self._fired.ticket(), self._brake.ticket()}
        self.DeclareVectorOutputPort("braking", 1, self._calc, prerequisites_of_calc=inputs)

    def _calc(self, context, output) -> None:
        quiet = all(port.Eval(context)[0] <= 0.5 for port in (self._fired, self._brake))
        output.SetAtIndex(0, 0.0 if quiet else 1.0)  # NaN <= 0.5 is False: brake
