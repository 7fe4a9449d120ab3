"""StateEstimator: the safety layer's view of the arm's state. The measured state, filtered
against sensor noise by a model-based observer (when the scenario declares noise), then
extrapolated over the known latency with the torques already commanded (a Smith-predictor-like
dead-time compensation)."""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem, ValueProducer

from drake_brake.checks import check_control_period, check_non_negative, check_positive, check_ticks
from drake_brake.dynamics import Dynamics
from drake_brake.errors import DrakeBrakeError
from drake_brake.systems.failsafe import SAFETY_ERRORS, FailureLog


def compiled_dynamics(plant: MultibodyPlant):
    """kernel/chain.py's compiled terms (or Drake's where it does not cover the plant)."""
    from drake_brake.kernel.chain import compiled_terms

    return compiled_terms(plant)[0]


def extrapolate(dynamics: Dynamics, x: np.ndarray, torques, dt: float, bias=None) -> np.ndarray:
    """The state after applying each torque of `torques` (oldest first) for `dt` s from x = [q; v],
    integrating M(q) q̈ = τ − C(q, q̇) q̇ − g(q) with one classical Runge–Kutta step per torque;
    `bias` (n, rad/s²) an acceleration added to the model's, constant over the step."""
    x = np.array(x, dtype=float)
    for tau in torques:
        x = dynamics.rk4_step(x, np.asarray(tau, dtype=float), dt)
        if bias is not None:
            n = len(bias)
            x[:n] += 0.5 * dt * dt * bias
            x[n:] += dt * bias
    return x


@dataclasses.dataclass(frozen=True)
class ObserverBounds:
    """What the observer is told of the measurement and of the model's error."""

    position_noise: float  # σ_q, rad, of the measured q
    velocity_noise: float  # σ_v, rad/s, of the measured q̇
    position_resolution: float  # rad, the encoder's step (adds a uniform error of variance r²/12)
    # σ_a, rad/s², per joint (n): the acceleration error of the model (payload, friction, ...)
    acceleration_noise: np.ndarray
    bias_time: float  # s: the model error may change by σ_a within this time (σ_b = σ_a / it)


def joint_gain(
    period: float, sigma_q: float, sigma_v: float, sigma_a: float, sigma_b: float
) -> tuple[np.ndarray, np.ndarray]:
    """(K (3×2), P (3×3)): the steady-state Kalman gain and a-posteriori error covariance of one
    joint as z = [q, q̇, b] (b: the model's acceleration error), measured y = [q, q̇]:

        z_{k+1} = F z_k + G w_k,  F = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],  G = [[T²/2, 0],
        [T, 0], [0, T]],  w ~ N(0, diag(σ_a², σ_b²)),  R = diag(σ_q², σ_v²)

    (σ_a white acceleration noise, σ_b the random-walk rate of b, rad/s³). The model's own
    prediction (the RK4 step under the commanded torque) is the deterministic part of F z."""
    T = period
    F = np.array([[1.0, T, 0.5 * T * T], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    G = np.array([[0.5 * T * T, 0.0], [T, 0.0], [0.0, T]])
    H = np.eye(3)[:2]
    Q = G @ np.diag([sigma_a**2, sigma_b**2]) @ G.T
    # A measurement without noise would make R singular; a nanoradian keeps the Riccati equation
    # solvable and the gain then takes that measurement as it is.
    R = np.diag([max(sigma_q, 1e-9) ** 2, max(sigma_v, 1e-9) ** 2])
    P_prior = scipy.linalg.solve_discrete_are(F.T, H.T, Q, R)
    K = P_prior @ H.T @ np.linalg.inv(H @ P_prior @ H.T + R)
    return K, (np.eye(3) - K @ H) @ P_prior


def observer_gains(period: float, bounds: ObserverBounds) -> tuple[np.ndarray, np.ndarray]:
    """(K (n×3×2), σ (n×3)): each joint's steady-state gain (joint_gain) and the filtered
    estimate's standard deviations [q, q̇, b] it assumes, from the declared bounds."""
    sigma_q = np.hypot(bounds.position_noise, bounds.position_resolution / np.sqrt(12.0))
    gains, sigmas = [], []
    for a in np.asarray(bounds.acceleration_noise, dtype=float):
        K, P = joint_gain(period, sigma_q, bounds.velocity_noise, a, a / bounds.bias_time)
        gains.append(K)
        sigmas.append(np.sqrt(np.diag(P)))
    return np.array(gains), np.array(sigmas)


def estimate_velocity_sigma(
    period: float, latency_ticks: int, bounds: ObserverBounds
) -> np.ndarray:
    """rad/s per joint: σ of ``estimated_state``'s velocity error at the filter's steady state.
    The filtered error e = [e_q, e_v, e_b] (covariance P, joint_gain) carried over the latency's
    L extrapolation steps of T: the velocity error becomes e_v + L·T·e_b plus the L steps'
    white acceleration noise (σ_a), so σ² = P_vv + 2LT·P_vb + (LT)²·P_bb + L·T²·σ_a²."""
    sigma_q = np.hypot(bounds.position_noise, bounds.position_resolution / np.sqrt(12.0))
    L, T = latency_ticks, period
    out = []
    for a in np.asarray(bounds.acceleration_noise, dtype=float):
        _, P = joint_gain(period, sigma_q, bounds.velocity_noise, a, a / bounds.bias_time)
        var = P[1, 1] + 2.0 * L * T * P[1, 2] + (L * T) ** 2 * P[2, 2] + L * T * T * a * a
        out.append(np.sqrt(var))
    return np.array(out)


def check_bounds(bounds: ObserverBounds, n: int) -> ObserverBounds:
    check_non_negative("sensing.position_noise", bounds.position_noise, "rad")
    check_non_negative("sensing.velocity_noise", bounds.velocity_noise, "rad/s")
    check_non_negative("sensing.position_resolution", bounds.position_resolution, "rad")
    check_positive("sensing.filter.bias_time", bounds.bias_time, "s")
    a = np.asarray(bounds.acceleration_noise, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a) & (a > 0)):
        raise DrakeBrakeError(
            f"sensing.filter.acceleration_noise: must be {n} numbers > 0 rad/s², got "
            f"{bounds.acceleration_noise}"
        )
    return bounds


class StateEstimator(LeafSystem):
    """Where the arm will be when a torque computed now reaches the motors.

    .. pydrake_system::

        name: StateEstimator
        input_ports:
        - measured_state
        - command
        output_ports:
        - estimated_state
        - filtered_state

    With L = ``latency_ticks`` the total latency the safety layer is told of (measurement L_s +
    actuation L_a), a consumer updating at t_k reads ``measured_state`` y_k = x(t_{k−L_s}), and
    the torque it computes reaches the motors at t_{k+L_a}. Between those instants the motors
    run the commands computed at t_{k−L}, ..., t_{k−1} (oldest first), all already known: so
    ``estimated_state`` is x̂_k = x̂(t_{k+L_a}), y_k integrated over those L commands on the
    robot model (M, C q̇, g of ``plant``, one RK4 step per period, `extrapolate`). The braking
    controller then acts on the state its torque will meet (Algorithm 3's dead-beat step on a
    one-tick-old velocity is what made the loop unstable), and the predictor predicts the stop
    from where braking would begin, the motion under the already commanded (nominal) torques
    included.

    ``command`` is the torque switch's output, the commanded torque (not the delayed one). At
    t_k, before the discrete updates, it holds u_{k−1}; discrete state holds the ones before it
    [u_{k−2}, ...] (each update pushes the input), initially ``initial_command`` (n, default
    zeros; the diagram passes the torque holding the arm at its initial pose).

    The observer (only with ``observer``, ObserverBounds; the diagram gives it when the scenario
    declares noise). Per joint, z = [q, q̇, b], b the model's acceleration error. Every tick,
    before the latency's extrapolation, the measurement y_k is filtered:

        z⁻ = [RK4 step of z_{k−1}'s [q; q̇] under u_{k−L−1} (the torque the motors ran over
              the measurement's last period), with b_{k−1} added to the model's q̈; b_{k−1}]
        z_k = z⁻ + K (y_k − [q⁻; q̇⁻]),   K per joint, n × 3 × 2: `observer_gains`

    ``filtered_state`` is z_k's [q; q̇] (the state at t_{k−L_s}), ``estimated_state`` it
    extrapolated as above (b included). z is discrete state (initially ``initial_state`` (2n,
    default zeros), at rest, b = 0), updated every period with what the outputs computed, so
    consumers at t_k see y_k already filtered (no tick of delay). What it assumes: the noise is
    white, Gaussian and of the declared σ_q, σ_v (plus the encoder's r²/12); the model's error
    is an acceleration b that may change by σ_a within ``bias_time`` (σ_b = σ_a / bias_time,
    random walk) plus white σ_a; the gains are those of the double integrator, the coupling
    through M(q) left to the model's prediction. How much it lags: a constant model error is
    tracked with none (b takes it up, in ~3·bias_time); an error that appears at once (a
    payload of Δm when braking begins, ΔM q̈; a friction that switches sign) lags while b
    converges, the larger the σ_a the sooner; the lag is linear in the error's size, a true
    error beyond σ_a is tracked too, proportionally later (docs/imperfect_world.md gives the
    lag and the filtered noise for the shipped noise figures). Without the
    observer (L = 0) the output is ``measured_state`` itself (feedthrough, bit for bit), and
    ``filtered_state`` is always the measurement then. The extrapolation is exact only as far
    as the model is the truth and L the true latency: a longer true latency is outside what
    this compensates (the run summary says so).

    This is the one place the latency is compensated: the braking controller and the predictor
    both read ``estimated_state`` (so they agree on the state, as they share the law), and the
    nominal controller, not safety-relevant, reads the measured state.
    """

    def __init__(
        self,
        *,
        plant: MultibodyPlant,
        period: float,
        latency_ticks: int = 0,
        initial_command=None,
        observer: ObserverBounds | None = None,
        initial_state=None,
        compiled: bool = False,
    ):
        super().__init__()
        self.failures = FailureLog()  # updates whose estimate could not be computed
        n = plant.num_positions()
        self.n = n
        self.period = check_control_period(period, "state estimator: period")
        self.latency_ticks = check_ticks("state estimator: latency_ticks", latency_ticks)
        # compiled: kernel/chain.py's terms and RK4 step (the same to rounding), where it covers
        # the plant.
        self._dynamics = compiled_dynamics(plant) if compiled else Dynamics(plant)
        u0 = _finite_vector("initial_command", initial_command, n)
        self.observer = None if observer is None else check_bounds(observer, n)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._command = self.DeclareVectorInputPort("command", n)
        L = self.latency_ticks
        # The filter needs the command one tick older than the extrapolation does.
        depth = L - 1 + (observer is not None)
        self._buffer = self._filter = None
        if depth >= 1:
            self._buffer = self.DeclareDiscreteState(np.tile(u0, depth))
        if observer is not None:
            self.gain, self.sigma = observer_gains(self.period, observer)
            x0 = _finite_vector("initial_state", initial_state, 2 * n)
            self._filter = self.DeclareDiscreteState(np.concatenate([x0, np.zeros(n)]))
            # z_k once a tick: the output and the update both need it (one RK4 step each).
            self._filtered = self.DeclareCacheEntry(
                "filtered z_k",
                ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(3 * n)),
                    calc=lambda context, value: value.set_value(self._filter_step(context)),
                ),
            )
        if self._buffer is not None or self._filter is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=self.period, offset_sec=0.0, update=self._update
            )
        self.DeclareVectorOutputPort("estimated_state", 2 * n, self._calc)
        self.DeclareVectorOutputPort(
            "filtered_state",
            2 * n,
            lambda context, output: output.SetFromVector(self.filtered(context)[: 2 * n]),
        )

    def _older(self, context) -> np.ndarray:
        """The buffered commands [u_{k−2}, u_{k−3}, ...] (rows)."""
        if self._buffer is None:
            return np.zeros((0, self.n))
        return context.get_discrete_state(self._buffer).get_value().reshape(-1, self.n)

    def commands(self, context) -> list[np.ndarray]:
        """The L torques applied between the measured state and the estimate, oldest first."""
        L = self.latency_ticks
        if L == 0:
            return []
        newest = np.array(self._command.Eval(context), dtype=float)
        return [*self._older(context)[: L - 1][::-1], newest]

    def filtered(self, context) -> np.ndarray:
        """z_k = [q; q̇; b] (3n), the measurement y_k filtered (without an observer: [y_k; 0])."""
        if self._filter is None:
            y = np.asarray(self._measured.Eval(context), dtype=float)
            return np.concatenate([y, np.zeros(self.n)])
        return self._filtered.Eval(context)

    def _filter_step(self, context) -> np.ndarray:
        n, y = self.n, np.asarray(self._measured.Eval(context), dtype=float)
        z = context.get_discrete_state(self._filter).get_value()
        L = self.latency_ticks
        applied = self._older(context)[L - 1] if L else self._command.Eval(context)
        bias = z[2 * n :]
        x = extrapolate(self._dynamics, z[: 2 * n], [applied], self.period, bias)
        innovation = (y - x).reshape(2, n).T  # row i: joint i's [q, q̇] residual
        correction = np.einsum("ijk,ik->ji", self.gain, innovation)  # 3 × n
        return np.concatenate([x, bias]) + correction.reshape(-1)

    def _calc(self, context, output: BasicVector) -> None:
        if self._filter is None:
            y = self._measured.Eval(context)
            if self.latency_ticks == 0:
                output.SetFromVector(y)
                return
            output.SetFromVector(
                extrapolate(self._dynamics, y, self.commands(context), self.period)
            )
            return
        z, n = self.filtered(context), self.n
        output.SetFromVector(
            extrapolate(self._dynamics, z[: 2 * n], self.commands(context), self.period, z[2 * n :])
        )

    def _update(self, context, discrete_state) -> EventStatus:
        if self._filter is not None:
            try:
                z = self.filtered(context)
            except SAFETY_ERRORS as e:
                # No estimate: NaN, which the predictor cannot predict from (the trigger fires).
                self.failures.record(context.get_time(), e)
                z = np.full(discrete_state.get_mutable_vector(self._filter).size(), np.nan)
            discrete_state.get_mutable_vector(self._filter).SetFromVector(z)
        if self._buffer is not None:
            old = context.get_discrete_state(self._buffer).get_value()
            u = self._command.Eval(context)
            discrete_state.get_mutable_vector(self._buffer).SetFromVector(
                np.concatenate([u, old[: -self.n]])
            )
        return EventStatus.Succeeded()


def _finite_vector(name: str, value, size: int) -> np.ndarray:
    """value as `size` finite numbers (None: zeros)."""
    v = np.zeros(size) if value is None else np.asarray(value, dtype=float)
    if v.shape != (size,) or not np.all(np.isfinite(v)):
        raise DrakeBrakeError(f"state estimator: {name} must be {size} finite numbers, got {v}")
    return v
