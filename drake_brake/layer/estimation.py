"""What the safety layer's state estimate is told, and what follows from its error: the
observer's noise bounds, the state error the trigger's noise margin covers, and the speed below
which the hold latches."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_brake.dynamics import Dynamics
from drake_brake.model import resting_state
from drake_brake.robot import Robot
from drake_brake.scenario import Scenario
from drake_brake.systems import StateEstimator
from drake_brake.systems.state_estimator import ObserverBounds, estimate_velocity_sigma


def make_state_estimator(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None = None
) -> StateEstimator:
    """The safety layer's StateEstimator over the latency it is told of. With noise declared
    (sensing.filtered()) it filters the measurement (observer_bounds; `ends`: the arms at the
    corners of the declared ranges, model.payload_range_plants)."""
    x0, g = resting_state(scenario, robot)
    return StateEstimator(
        plant=robot.plant,
        period=scenario.control_period,
        latency_ticks=scenario.assumed_latency_ticks(),
        initial_command=g,
        observer=observer_bounds(scenario, robot, ends),
        initial_state=x0,
        compiled=scenario.compiled,
    )


def state_error(scenario: Scenario, estimator: StateEstimator):
    """(σ_q, σ_v) per joint of the state the safety layer predicts from: the filter's (its
    steady-state error, StateEstimator.sigma) or, unfiltered, the declared noise; None without
    noise (the trigger then adds no margin)."""
    if estimator.observer is not None:
        return estimator.sigma[:, 0], estimator.sigma[:, 1]
    s, n = scenario.sensing, estimator.n
    if s.position_noise == s.velocity_noise == s.position_resolution == 0:
        return None
    sigma_q = float(np.hypot(s.position_noise, s.position_resolution / np.sqrt(12.0)))
    return np.full(n, sigma_q), np.full(n, float(s.velocity_noise))


# σ of the estimate's velocity error added to rest_velocity for the hold's latch, per joint: an
# estimate at rest passes on all 7 joints at once at 98 % of the ticks (0.9973⁷, Gaussian), and
# a joint the estimate shows within it moves at most rest_velocity + 2·3σ, but for a 3σ error.
LATCH_NOISE_SIGMAS = 3.0


def latch_velocity(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> np.ndarray:
    """rad/s per joint: the speed below which the braking controller latches its hold (every
    |q̇_i| of the estimated state, or of the law's next step: HoldLatch): rest_velocity plus
    LATCH_NOISE_SIGMAS × σ of the estimate's velocity error — the filter's, carried over the
    latency (state_estimator.estimate_velocity_sigma) where it filters, the sensing's σ_v where
    it does not (the raw measurement), none without noise. The filter's σ, not the
    measurement's: the estimate the controller latches on is the filtered one, much less noisy,
    and 3σ_v of the raw noise would let it latch while the arm still moved."""
    sensing, rest = scenario.sensing, scenario.rest_velocity
    bounds = observer_bounds(scenario, robot, ends)
    if bounds is not None:
        latency = scenario.assumed_latency_ticks()
        sigma = estimate_velocity_sigma(scenario.control_period, latency, bounds)
    else:
        sigma = np.full(robot.n, float(sensing.velocity_noise))
    return rest + LATCH_NOISE_SIGMAS * sigma


# rad/s², the least acceleration error the observer allows for on any joint: what the model
# leaves out whatever the payload (joint friction: 0.5 rad/s² is ≈ 1.7 N·m on the drive-train
# LWR's joints 1–4, whose reflected rotor inertia alone is 3.4 kg·m²; the RK4 step's own error
# is far below it).
MIN_ACCELERATION_NOISE = 0.5
# Configurations over which the payload range's acceleration error is bounded: the motion's
# own, and this many drawn uniformly within the joint limits (seeded).
PAYLOAD_SAMPLES = 32


def observer_bounds(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> ObserverBounds | None:
    """What the state estimator's observer is told (None: no observer, sensing.filtered()):
    the declared noise and sensing.filter's acceleration noise, by default
    payload_acceleration_error (at least MIN_ACCELERATION_NOISE)."""
    sensing = scenario.sensing
    if not sensing.filtered():
        return None
    a = sensing.filter.acceleration_noise
    if a > 0:
        sigma_a = np.full(robot.n, float(a))
    else:
        payload = payload_acceleration_error(scenario, robot, ends)
        sigma_a = np.maximum(payload, MIN_ACCELERATION_NOISE)
    return ObserverBounds(
        position_noise=sensing.position_noise,
        velocity_noise=sensing.velocity_noise,
        position_resolution=sensing.position_resolution,
        acceleration_noise=sigma_a,
        bias_time=sensing.filter.bias_time,
    )


def payload_acceleration_error(
    scenario: Scenario, robot: Robot, ends: Sequence[MultibodyPlant] | None
) -> np.ndarray:
    """rad/s², per joint: the largest |M⁻¹(g_end − g)| of the model (its payload the range's
    midpoint) against the arms at the range's ends, over the motion's configurations and
    PAYLOAD_SAMPLES random ones: how far the model's q̈ is off at rest for any declared payload
    (zeros without a range). ΔM q̈ is left to the observer's bias_time."""
    if not ends:
        return np.zeros(robot.n)
    model, others = Dynamics(robot.plant), [Dynamics(p) for p in ends]
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    motion = [scenario.motion.initial, *scenario.motion.waypoints]
    rng = np.random.default_rng(0)
    zero = np.zeros(robot.n)
    worst = zero.copy()
    for q in [*np.asarray(motion, dtype=float), *rng.uniform(lo, hi, (PAYLOAD_SAMPLES, robot.n))]:
        M, _, g = model.terms(q, zero)
        for other in others:
            worst = np.maximum(worst, np.abs(np.linalg.solve(M, other.terms(q, zero)[2] - g)))
    return worst
