"""segments.py: the axis-segment distance (a lower bound the Clearance culls coal pairs with)
against brute force, and the bound below coal's distances."""

import numpy as np
from pydrake.geometry import Box, Cylinder

from drake_brake.scene.segments import axis_of, segment_distances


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


def test_axes_of_shapes():
    assert axis_of(Cylinder(0.1, 0.4), 9.0) == (0.2, 0.1)
    assert axis_of(Box(1, 1, 1), 0.87) == (0.0, 0.87)
