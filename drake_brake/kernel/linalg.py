"""Small matrix–vector products for the kernels: loops, cheaper than a BLAS call at n = 7, and
summed in a fixed order (the same rounding in every kernel). The eigendecomposition and SPD
solves are kernel/eigen.py's. The _into forms write a given array (the prediction's workspace:
at n = 7 an allocation costs about as much as the product)."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def mv_into(A, x, out):
    """out = A @ x (out must not be x). Each sum runs over j in order from 0.0, as a dot
    product's loop: four rows' sums at a time, in registers (at n = 7 a lone sum waits on its
    adds' latency, and sums kept in `out` on its stores)."""
    n, m = A.shape
    i = 0
    while i + 3 < n:
        s0 = s1 = s2 = s3 = 0.0
        for j in range(m):
            xj = x[j]
            s0 += A[i, j] * xj
            s1 += A[i + 1, j] * xj
            s2 += A[i + 2, j] * xj
            s3 += A[i + 3, j] * xj
        out[i], out[i + 1], out[i + 2], out[i + 3] = s0, s1, s2, s3
        i += 4
    for r in range(i, n):
        s = 0.0
        for j in range(m):
            s += A[r, j] * x[j]
        out[r] = s


@numba.njit(cache=True, inline="always")
def mtv_into(A, x, out):
    """out = A.T @ x (out must not be x); each sum over i in order from 0.0, four at a time,
    as mv_into's."""
    n, m = A.shape
    j = 0
    while j + 3 < m:
        s0 = s1 = s2 = s3 = 0.0
        for i in range(n):
            xi = x[i]
            s0 += A[i, j] * xi
            s1 += A[i, j + 1] * xi
            s2 += A[i, j + 2] * xi
            s3 += A[i, j + 3] * xi
        out[j], out[j + 1], out[j + 2], out[j + 3] = s0, s1, s2, s3
        j += 4
    for c in range(j, m):
        s = 0.0
        for i in range(n):
            s += A[i, c] * x[i]
        out[c] = s


@numba.njit(cache=True)
def mv(A, x):
    """A @ x."""
    out = np.empty(A.shape[0])
    mv_into(A, x, out)
    return out


@numba.njit(cache=True)
def mtv(A, x):
    """A.T @ x."""
    out = np.empty(A.shape[1])
    mtv_into(A, x, out)
    return out


@numba.njit(cache=True, inline="always")
def max_abs(x):
    """np.max(np.abs(x)) of a non-empty x, NaN included, without the temporary."""
    m = abs(x[0])
    for i in range(1, x.shape[0]):
        a = abs(x[i])
        if a > m or math.isnan(a):
            m = a
    return m
