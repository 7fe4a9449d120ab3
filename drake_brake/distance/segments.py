"""Lower bounds on shape distances from their axes: a cylinder (or capsule) of radius r lies
within r of its axis segment, so the distance between two such shapes is at least the distance
between their axis segments less both radii (any other bounded shape: its origin and bounding
radius, a segment of length 0; shapes.axis_of). They order a configuration's pairs and cull
those that cannot be the closest: pair_lower_bounds compiled (the hot path), and
pair_lower_bounds_numpy, its reference and the path without compiled kernels."""

from __future__ import annotations

import math

import numba
import numpy as np

import drake_brake.kernel  # noqa: F401  (before any njit: the keyed numba cache)

_EPS = 1e-12


def segment_distances(p1, q1, p2, q2) -> np.ndarray:
    """(N,) distances between the segments [p1, q1] and [p2, q2] (rows of (N, 3) arrays),
    degenerate segments (points) included: Ericson, Real-Time Collision Detection §5.1.9,
    vectorised."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = np.einsum("ij,ij->i", d1, d1), np.einsum("ij,ij->i", d2, d2)
    b, c, f = (np.einsum("ij,ij->i", x, y) for x, y in ((d1, d2), (d1, r), (d2, r)))
    denom = a * e - b * b
    safe_a, safe_e = np.where(a > _EPS, a, 1.0), np.where(e > _EPS, e, 1.0)
    s = np.where(
        denom > _EPS * np.maximum(a * e, 1.0),
        (b * f - c * e) / np.where(denom > 0, denom, 1.0),
        0.0,
    )
    s = np.clip(s, 0.0, 1.0)
    t = (b * s + f) / safe_e
    # t outside [0, 1]: clamp it and recompute s for the clamped t.
    low, high = t < 0.0, t > 1.0
    s = np.where(low, np.clip(-c / safe_a, 0.0, 1.0), s)
    s = np.where(high, np.clip((b - c) / safe_a, 0.0, 1.0), s)
    t = np.clip(t, 0.0, 1.0)
    # Degenerate segments: a point has s = 0 (or t = 0).
    s = np.where(a <= _EPS, 0.0, s)
    t = np.where(e <= _EPS, np.where(a <= _EPS, 0.0, t), t)
    t = np.where((a <= _EPS) & (e > _EPS), np.clip(f / safe_e, 0.0, 1.0), t)
    s = np.where((e <= _EPS) & (a > _EPS), np.clip(-c / safe_a, 0.0, 1.0), s)
    gap = (p1 + d1 * s[:, None]) - (p2 + d2 * t[:, None])
    return np.linalg.norm(gap, axis=1)


# The compiled bounds work on 3-tuples: no array is allocated per pair (the segments'
# temporaries would be allocated for every pair, many for a person against the arm).


@numba.njit(cache=True, inline="always")
def _dot(u, v) -> float:
    """u · v summed in index order (`@` would be BLAS's ddot, whose summation order is the
    library's choice)."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@numba.njit(cache=True, inline="always")
def _axpy(p, d, s):
    """p + d·s, 3-tuples."""
    return (p[0] + d[0] * s, p[1] + d[1] * s, p[2] + d[2] * s)


@numba.njit(cache=True, inline="always")
def _sub(u, v):
    return (u[0] - v[0], u[1] - v[1], u[2] - v[2])


@numba.njit(cache=True, inline="always")
def _segment_distance(p1, q1, p2, q2) -> float:
    """One row of segment_distances, the same steps in scalars (3-tuples)."""
    d1, d2, r = _sub(q1, p1), _sub(q2, p2), _sub(p1, p2)
    a, e = _dot(d1, d1), _dot(d2, d2)
    b, c, f = _dot(d1, d2), _dot(d1, r), _dot(d2, r)
    denom = a * e - b * b
    safe_a = a if a > _EPS else 1.0
    safe_e = e if e > _EPS else 1.0
    s = 0.0
    if denom > _EPS * max(a * e, 1.0):
        s = min(max((b * f - c * e) / denom, 0.0), 1.0)
    t = (b * s + f) / safe_e
    if t < 0.0:
        s = min(max(-c / safe_a, 0.0), 1.0)
    elif t > 1.0:
        s = min(max((b - c) / safe_a, 0.0), 1.0)
    t = min(max(t, 0.0), 1.0)
    if a <= _EPS:
        s = 0.0
        t = min(max(f / safe_e, 0.0), 1.0) if e > _EPS else 0.0
    elif e <= _EPS:
        s = min(max(-c / safe_a, 0.0), 1.0)
    gap = _sub(_axpy(p1, d1, s), _axpy(p2, d2, t))
    return math.sqrt(_dot(gap, gap))


@numba.njit(cache=True, inline="always")
def _ends(X, g, h):
    """The axis segment's ends of geometry g posed by X[g], half length h."""
    x, y, z = X[g, 0, 3], X[g, 1, 3], X[g, 2, 3]
    u, v, w = X[g, 0, 2] * h, X[g, 1, 2] * h, X[g, 2, 2] * h
    return (x - u, y - v, z - w), (x + u, y + v, z + w)


@numba.njit(cache=True)
def pair_lower_bounds(X, ia, ib, axes, offset, out):
    """out[k] = segment distance of pair k's axes less both radii and offset[k]: geometry g
    posed by X[g] (G, 3, 4: X_WG's [R | p], its axis R's z column); pair k the geometries
    ia[k], ib[k] with axes[k] = (half length, radius) of each (axis_of); a half-space's inf
    radius gives -inf. Returns the pairs in increasing order of out (argsort), or an empty
    array if an entry is NaN (a pose not finite)."""
    nan = False
    for k in range(len(ia)):
        h_a, r_a, h_b, r_b = axes[k, 0], axes[k, 1], axes[k, 2], axes[k, 3]
        a0, a1 = _ends(X, ia[k], h_a)
        b0, b1 = _ends(X, ib[k], h_b)
        out[k] = _segment_distance(a0, a1, b0, b1) - r_a - r_b - offset[k]
        nan = nan or out[k] != out[k]
    if nan:
        return np.empty(0, dtype=np.int64)
    return np.argsort(out)


def pair_lower_bounds_numpy(X, ia, ib, axes, offset, out):
    """pair_lower_bounds with segment_distances (numpy): the same bounds, the same order."""
    ends = []
    for g, h in ((ia, axes[:, 0]), (ib, axes[:, 2])):
        p, z = X[g, :, 3], X[g, :, 2] * h[:, None]
        ends.append((p - z, p + z))
    (a0, a1), (b0, b1) = ends
    out[:] = segment_distances(a0, a1, b0, b1) - axes[:, 1] - axes[:, 3] - offset
    if np.isnan(out).any():
        return np.empty(0, dtype=np.int64)
    return np.argsort(out, kind="stable")
