"""Figures of merit: the chattering count on hand-built braking logs."""

import numpy as np
import pytest

from drake_brake.braking_simulator import BrakingLog
from drake_brake.metrics import braking_torque, chattering

DT = 0.001
TAU_LIMIT = 0.5 * np.array([176.0, 176, 100, 100, 100, 38, 38])
Q_REST = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.8, 0.1])


def _log(u: np.ndarray, dynamics) -> BrakingLog:
    """A log at rest at Q_REST whose braking torque ũ = τ − C q̇ − g is u (N, 7)."""
    N = len(u)
    q, v = np.tile(Q_REST, (N, 1)), np.zeros((N, 7))
    _, _, g = dynamics.terms(Q_REST, np.zeros(7))
    return BrakingLog(t=DT * np.arange(N), q=q, v=v, tau=u + g, ee=np.zeros((N, 3)), stop_index=0)


def test_braking_torque_removes_gravity_and_coriolis(dynamics):
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, (5, 7))
    v = rng.uniform(-1, 1, (5, 7))
    tau = rng.uniform(-1, 1, (5, 7)) * TAU_LIMIT
    log = BrakingLog(t=DT * np.arange(5), q=q, v=v, tau=tau, ee=np.zeros((5, 3)), stop_index=None)
    expected = []
    for qk, vk, tk in zip(q, v, tau, strict=True):
        _, Cv, g = dynamics.terms(qk, vk)
        expected.append(tk - Cv - g)
    np.testing.assert_allclose(braking_torque(log, dynamics), expected, rtol=1e-12, atol=1e-12)


def test_counts_sign_flips(dynamics):
    u = np.zeros((100, 7))
    u[:, 0] = 5.0  # constant braking: no flips
    u[-21:, 1] = 3.0 * (-1.0) ** np.arange(21)  # every tick of the 20 ms window: 20 flips
    u[-10:, 5] = [1, 1, -1, -1, -1, 1, 1, 1, 1, -1]  # 3 flips
    u[:, 6] = np.linspace(-2, 2, 100)  # one flip, but before the window
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 23


def test_window_bounds(dynamics):
    """The window holds the last window/dt + 1 ticks: a flip between the last 21 counts."""
    u = np.full((100, 7), 1.0)
    u[-21:, 2] = -1.0  # flip between tick N-22 and N-21: outside
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 0
    u[-20:, 2] = 1.0  # flip between N-21 and N-20: inside
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 1
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT, window=0.005) == 0


def test_ignores_noise_below_threshold(dynamics):
    rng = np.random.default_rng(1)
    u = np.zeros((100, 7))
    # Rounding-size noise around zero, below noise·tau_limit = 1e-3·τ_lim.
    u += rng.uniform(-0.9e-3, 0.9e-3, (100, 7)) * TAU_LIMIT
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 0
    # The same noise scaled above the threshold is counted.
    assert chattering(_log(10 * u, dynamics), dynamics, TAU_LIMIT) > 10
    # A raised threshold ignores it again.
    assert chattering(_log(10 * u, dynamics), dynamics, TAU_LIMIT, noise=1e-2) == 0


def test_coming_on_and_off_is_not_chattering(dynamics):
    u = np.zeros((100, 7))
    u[-15:-10, 3] = 4.0  # 0 -> + -> 0
    u[-8:, 4] = -4.0  # 0 -> -
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 0
    # + -> 0 -> - is a reversal across a gap: counted once.
    u[-5:, 3] = -4.0
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == 1


def test_gravity_at_rest_is_not_chattering(dynamics):
    """τ = g(q) may change sign between joints or ticks; only ũ counts."""
    log = _log(np.zeros((50, 7)), dynamics)
    assert np.any(log.tau < 0) and np.any(log.tau > 0)
    assert chattering(log, dynamics, TAU_LIMIT) == 0


@pytest.mark.parametrize(("joint", "expected"), [(0, 0), (6, 20)])
def test_per_joint_threshold(dynamics, joint, expected):
    """The threshold scales with each joint's limit: 0.05 N·m is noise for joint 1, not joint 7."""
    u = np.zeros((100, 7))
    u[-21:, joint] = 0.05 * (-1.0) ** np.arange(21)
    assert chattering(_log(u, dynamics), dynamics, TAU_LIMIT) == expected
