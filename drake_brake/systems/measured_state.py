"""MeasuredState: what the controllers measure of the arm's state (latency, encoder, noise)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_brake.checks import check_control_period, check_non_negative, check_ticks
from drake_brake.errors import DrakeBrakeError


def quantise(q: np.ndarray, resolution: float) -> np.ndarray:
    """q rounded to the nearest multiple of `resolution` (an encoder's step); q itself for 0."""
    if resolution == 0.0:
        return np.asarray(q, dtype=float)
    return resolution * np.round(np.asarray(q, dtype=float) / resolution)


class MeasuredState(LeafSystem):
    """The arm's state as the controllers measure it: sampled every control period, held
    ``latency_ticks`` periods, q quantised to ``position_resolution``, Gaussian noise added.

    .. pydrake_system::

        name: MeasuredState
        input_ports:
        - state
        output_ports:
        - measured_state

    ``state`` is the plant's [q; v] (2n); ``measured_state`` the measurement y_k read by every
    consumer updating at t_k = k·period:

        y_k = [quantise(q(t_{k−L}), resolution); v(t_{k−L})] + [σ_q·w_q; σ_v·w_v],  L = latency

    with w standard normal, drawn for tick k from ``numpy.random.default_rng([seed, k])`` (so a
    run is reproducible whatever the order contexts are copied or events run in).

    Timing. Drake's Simulator applies, at t_k, every unrestricted update and then every discrete
    update, each reading the context as it was before its group; a consumer at t_k (the
    predictor's unrestricted update, the controllers' discrete ones) therefore reads this system
    as the update of t_{k−1} left it. So:

    - L = 0: the output is direct feedthrough of the input (quantised, plus the noise w_k held
      in the state since t_{k−1}): consumers at t_k see x(t_k) itself, as with no system at
      all (with no resolution and no noise the output is the input, bit for bit).
    - L ≥ 1: discrete state holds the last L measurements [y_{k−1}, ..., y_{k−L}] (the update at
      t_k pushes y_k, taken from the input at t_k); the output is the oldest, y_{k−L}, which is
      what consumers at t_k see. No feedthrough.

    Discrete state: [tick k (the next measurement's index), w_k (2n)] and the buffer (L × 2n).
    The noise of the next measurement is drawn in the update event and kept in the state, so the
    output's Calc has no side effects. Before t = 0 the buffer holds ``initial_state`` (quantised,
    no noise): the arm was at rest there. ``initial_state`` defaults to zeros.
    """

    def __init__(
        self,
        *,
        n: int,
        period: float,
        latency_ticks: int = 0,
        position_resolution: float = 0.0,
        position_noise: float = 0.0,
        velocity_noise: float = 0.0,
        seed: int = 0,
        initial_state=None,
    ):
        super().__init__()
        if not (isinstance(n, int) and n > 0):
            raise DrakeBrakeError(f"measured state: n must be an integer ≥ 1, got {n}")
        self.n = n
        self.period = check_control_period(period, "measured state: period")
        self.latency_ticks = check_ticks("sensing.latency_ticks", latency_ticks)
        self.position_resolution = check_non_negative(
            "sensing.position_resolution", position_resolution, "rad"
        )
        self.sigma = np.concatenate(
            [
                np.full(n, check_non_negative("sensing.position_noise", position_noise, "rad")),
                np.full(n, check_non_negative("sensing.velocity_noise", velocity_noise, "rad/s")),
            ]
        )
        self.seed = check_ticks("sensing.seed", seed)
        x0 = np.zeros(2 * n) if initial_state is None else np.asarray(initial_state, dtype=float)
        if x0.shape != (2 * n,) or not np.all(np.isfinite(x0)):
            raise DrakeBrakeError(
                f"measured state: initial_state must be {2 * n} finite numbers, got {x0}"
            )
        self._input = self.DeclareVectorInputPort("state", 2 * n)
        self._tick = self.DeclareDiscreteState(np.concatenate([[0.0], self.noise(0)]))
        L = self.latency_ticks
        if L > 0:
            y0 = self._quantised(x0)
            self._buffer = self.DeclareDiscreteState(np.tile(y0, L))
            # The output is the buffer alone: no direct feedthrough.
            prerequisites = {"prerequisites_of_calc": {self.discrete_state_ticket(self._buffer)}}
        else:
            self._buffer = None
            prerequisites = {}  # every source: the input (feedthrough) and the noise
        self.DeclareVectorOutputPort("measured_state", 2 * n, self._calc, **prerequisites)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=0.0, update=self._update
        )

    def noise(self, k: int) -> np.ndarray:
        """σ·w_k, the noise of measurement k (zeros when σ = 0)."""
        if not np.any(self.sigma):
            return np.zeros(2 * self.n)
        rng = np.random.default_rng([self.seed, int(k)])
        return self.sigma * rng.standard_normal(2 * self.n)

    def _quantised(self, x: np.ndarray) -> np.ndarray:
        x = np.array(x, dtype=float)
        x[: self.n] = quantise(x[: self.n], self.position_resolution)
        return x

    def _measure(self, context) -> np.ndarray:
        """y_k from the input now and the noise w_k held in the state."""
        noise = context.get_discrete_state(self._tick).get_value()[1:]
        return self._quantised(self._input.Eval(context)) + noise

    def _calc(self, context, output: BasicVector) -> None:
        if self._buffer is None:
            output.SetFromVector(self._measure(context))
        else:
            buffer = context.get_discrete_state(self._buffer).get_value()
            output.SetFromVector(buffer[-2 * self.n :])

    def _update(self, context, discrete_state) -> EventStatus:
        k = int(round(context.get_discrete_state(self._tick).GetAtIndex(0)))
        if self._buffer is not None:
            y = self._measure(context)
            old = context.get_discrete_state(self._buffer).get_value()
            discrete_state.get_mutable_vector(self._buffer).SetFromVector(
                np.concatenate([y, old[: -2 * self.n]])
            )
        discrete_state.get_mutable_vector(self._tick).SetFromVector(
            np.concatenate([[k + 1.0], self.noise(k + 1)])
        )
        return EventStatus.Succeeded()
