"""distance/segments.py: the axis-segment distance (a lower bound the Clearance orders and culls
pairs with) against brute force; the compiled pair bounds against their numpy reference."""

import math

import numpy as np
import pytest

from drake_brake.distance.segments import (
    pair_lower_bounds,
    pair_lower_bounds_numpy,
    segment_distances,
)


def test_segment_distances_match_brute_force():
    rng = np.random.default_rng(0)
    n = 600
    p1, q1, p2, q2 = (rng.normal(size=(n, 3)) for _ in range(4))
    q1[:60] = p1[:60]  # points
    q2[60:120] = p2[60:120]
    q2[120:180] = p2[120:180] + 0.7 * (q1[120:180] - p1[120:180])  # parallel
    d = segment_distances(p1, q1, p2, q2)
    s = np.linspace(0.0, 1.0, 301)
    for k in range(n):
        a = p1[k] + np.outer(s, q1[k] - p1[k])
        b = p2[k] + np.outer(s, q2[k] - p2[k])
        brute = np.min(np.linalg.norm(a[:, None] - b[None], axis=2))
        assert d[k] <= brute + 1e-12  # never above: a lower bound stays one
        assert brute - d[k] < 5e-3  # and close (the grid's resolution)


@pytest.mark.parametrize("bounds", [pair_lower_bounds, pair_lower_bounds_numpy])
def test_the_pair_bounds_match_the_numpy_segments(bounds):
    """pair_lower_bounds (Clearance's hot path) and pair_lower_bounds_numpy (its reference, the
    path without compiled kernels) against segment_distances less the radii and offsets,
    degenerate and parallel axes and a half-space's infinite radius included."""
    rng = np.random.default_rng(1)
    g, n = 20, 400
    centre = rng.normal(size=(g, 3))
    axis = rng.normal(size=(g, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    axis[5] = axis[4]  # parallel axes
    ia, ib = rng.integers(0, g, n), rng.integers(0, g, n)
    ia[:20], ib[:20] = 4, 5
    axes = rng.uniform(0.0, 0.5, (n, 4))
    axes[20:80, 0] = 0.0  # points
    axes[50:110, 2] = 0.0
    axes[-1, 3] = np.inf
    offset = rng.uniform(0.0, 0.3, n)
    out = np.zeros(n)
    X = np.zeros((g, 3, 4))  # the poses: only the axis (z column) and origin count
    X[:, :, 2], X[:, :, 3] = axis, centre
    order = bounds(X, ia, ib, axes, offset, out)
    np.testing.assert_array_equal(out[order], np.sort(out))
    bad = X.copy()
    bad[ia[0], 0, 3] = math.nan  # a pose that is not finite: no order
    assert len(bounds(bad, ia, ib, axes, offset, np.zeros(n))) == 0
    h_a, r_a, h_b, r_b = axes.T
    a0, a1 = centre[ia] - axis[ia] * h_a[:, None], centre[ia] + axis[ia] * h_a[:, None]
    b0, b1 = centre[ib] - axis[ib] * h_b[:, None], centre[ib] + axis[ib] * h_b[:, None]
    expected = segment_distances(a0, a1, b0, b1) - r_a - r_b - offset
    np.testing.assert_allclose(out[:-1], expected[:-1], rtol=0.0, atol=1e-12)
    assert out[-1] == -np.inf


def test_the_compiled_pair_bounds_are_the_references_values_and_order():
    """The compiled bounds and the numpy ones: the same values (to rounding: the compiled loop
    and numpy's norm may round differently) and so the same order, the values being apart."""
    rng = np.random.default_rng(2)
    g, n = 12, 90
    X = np.zeros((g, 3, 4))
    axis = rng.normal(size=(g, 3))
    X[:, :, 2] = axis / np.linalg.norm(axis, axis=1)[:, None]
    X[:, :, 3] = rng.normal(size=(g, 3))
    ia, ib = rng.integers(0, g, n), rng.integers(0, g, n)
    axes = rng.uniform(0.0, 0.3, (n, 4))
    offset = rng.uniform(0.0, 0.1, n)
    fast, slow = np.zeros(n), np.zeros(n)
    order = pair_lower_bounds(X, ia, ib, axes, offset, fast)
    reference = pair_lower_bounds_numpy(X, ia, ib, axes, offset, slow)
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-14)
    assert np.all(np.diff(np.sort(slow)) > 1e-12)
    np.testing.assert_array_equal(order, reference)
