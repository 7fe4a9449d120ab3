"""JointFriction: the simulated arm's joint friction, as a generalized force on the plant."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_brake.checks import check_positive
from drake_brake.errors import DrakeBrakeError


def _per_joint(field: str, values: Sequence[float], n: int) -> np.ndarray:
    """values as n gains ≥ 0 (empty: n zeros); errors name `field`."""
    if len(values) == 0:
        return np.zeros(n)
    if len(values) != n:
        raise DrakeBrakeError(f"{field}: needs {n} values (one per joint), got {len(values)}")
    a = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(a) & (a >= 0)):
        raise DrakeBrakeError(f"{field}: every value must be ≥ 0, got {list(values)}")
    return a


class JointFriction(LeafSystem):
    """τ_f = −viscous·q̇ − coulomb·tanh(q̇/smoothing), per joint.

    .. pydrake_system::

        name: JointFriction
        input_ports:
        - state
        output_ports:
        - generalized_force

    ``state`` is the plant's [q; q̇]; connect ``generalized_force`` to the plant's
    ``applied_generalized_force`` input. Only the simulated world has it (the truth): the safety
    layer does not model friction. Stateless, direct feedthrough from ``state`` (the plant's state
    output does not depend on its inputs, so the loop is not algebraic). The tanh makes the
    Coulomb term smooth for the integrator: below `smoothing` rad/s it fades linearly to zero,
    so a joint at rest feels no static friction (no stiction). Near q̇ = 0 it acts as a damping
    of coulomb/smoothing, over the joint's inertia a rate λ; explicit steps of h stay stable
    while h·λ < 2. With the drive train's rotors (lwr4plus_drive.urdf, the shipped scenarios:
    M_ii ≥ 1.16 kg·m²) 5 N·m at 0.01 rad/s gives h·λ ≈ 0.4 at 1 ms, and the default's fixed
    1 ms RK2 steps follow a fine reference well below that smoothing
    (benchmarks/truth_integrator.py). On the data-sheet arm (lwr4plus.urdf, joint 7's M_77 =
    7e-5 kg·m²) the same friction is stiff (a time constant of 1e-7 s): keep coulomb/smoothing
    small on its distal joints.
    """

    def __init__(
        self,
        *,
        n: int,
        coulomb: Sequence[float] = (),
        viscous: Sequence[float] = (),
        smoothing: float = 0.01,
        field: str = "truth.friction",
    ):
        super().__init__()
        if not (isinstance(n, int) and n > 0):
            raise DrakeBrakeError(f"joint friction: n must be an integer ≥ 1, got {n}")
        self.n = n
        self.coulomb = _per_joint(f"{field}.coulomb", coulomb, n)
        self.viscous = _per_joint(f"{field}.viscous", viscous, n)
        self.smoothing = check_positive(f"{field}.smoothing", smoothing, "rad/s")
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorOutputPort("generalized_force", n, self._calc)

    def force(self, v: np.ndarray) -> np.ndarray:
        """τ_f for the joint velocities v (N·m)."""
        v = np.asarray(v, dtype=float)
        return -self.viscous * v - self.coulomb * np.tanh(v / self.smoothing)

    def _calc(self, context, output) -> None:
        output.SetFromVector(self.force(self._state.Eval(context)[self.n :]))
