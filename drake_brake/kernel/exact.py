"""The exact prediction (prediction/exact.py, ExactPredictor.predict) as one compiled loop: the
law's torque every control period (kernel/bang_bang.py law_torque: simultaneous braking), held
while RK4 integrates q̈ = M⁻¹(τ − C q̇ − g) of the arm (a world arm: a payload range's end) by
kernel/chain.py's terms; the path ends at rest or at the hold latch's "done".
"""

from __future__ import annotations

import numba
import numpy as np

from drake_brake.kernel.bang_bang import law_options, law_torque
from drake_brake.kernel.chain import rk4_step
from drake_brake.kernel.eigen import solve_spd
from drake_brake.kernel.varying_inertia import warm_up_state


@numba.njit(cache=True)
def predict(chain, world, law, latch, substeps, v_stop, ticks, q, v):
    """ExactPredictor.predict's loop: the states (k + 1, 2n) and the stop index (−1: none).
    law = law_options(law); latch = (has_latch, rest_velocity)."""
    n = q.shape[0]
    period, h = law[3], law[3] / substeps
    X = np.empty((ticks + 1, 2 * n))
    X[0, :n], X[0, n:] = q, v
    stop = 0 if np.max(np.abs(v)) <= v_stop else -1
    k = 0
    while stop < 0 and k < ticks:
        x = X[k].copy()
        tau, M, Cv, g = law_torque(
            chain, law[0], law[1], law[2], period, x[:n].copy(), x[n:].copy()
        )
        done = False
        if latch[0]:
            v_next = x[n:] + period * solve_spd(M, tau - Cv - g)
            done = np.max(np.abs(v_next)) <= latch[1]
        for _ in range(substeps):
            x = rk4_step(world, x, tau, h)
        k += 1
        X[k] = x
        if done or np.max(np.abs(x[n:])) <= v_stop:
            stop = k
    return X[: k + 1].copy(), stop


class CompiledExact:
    """ExactPredictor's loop for one (robot, law, options), compiled: built once (the chains
    checked against Drake), called every tick. `world`: the plant of the arm integrated (a
    payload range's end), `latch` the hold latch its path ends at (its "done" only: a latch
    with uncertain models, joint damping's creep, is left to Python by the caller)."""

    def __init__(self, *, robot, law, substeps, v_stop, max_time, world=None, latch=None):
        from drake_brake.kernel.chain import ChainDynamics

        self._chain = ChainDynamics(robot.plant).chain.arrays
        self._world = self._chain if world is None else ChainDynamics(world).chain.arrays
        self._law = law_options(law)
        rest = float(latch.rest_velocity) if latch is not None else 0.0
        self._latch = (latch is not None, rest)
        self._substeps, self._v_stop = int(substeps), float(v_stop)
        self._ticks = int(round(max_time / law.control_period))
        self(*warm_up_state(robot))  # compiles, or loads the cache, now rather than at a tick

    def __call__(self, q: np.ndarray, v: np.ndarray):
        """(states (k + 1, 2n), stop index or −1) from a checked state."""
        return predict(
            self._chain, self._world, self._law, self._latch, self._substeps, self._v_stop,
            self._ticks, q, v,
        )  # fmt: skip
