"""Small matrix–vector products for the kernels: loops, cheaper than a BLAS call at n = 7, and
summed in a fixed order (the same rounding in every kernel). The eigendecomposition and SPD
solves are kernel/eigen.py's. The _into forms write a given array (the prediction's workspace:
at n = 7 an allocation costs about as much as the product)."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def mv_into(A, x, out):
    """out = A @ x (out must not be x)."""
    n, m = A.shape
    for i in range(n):
        s = 0.0
        for j in range(m):
            s += A[i, j] * x[j]
        out[i] = s


@numba.njit(cache=True)
def mtv_into(A, x, out):
    """out = A.T @ x (out must not be x)."""
    n, m = A.shape
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += A[i, j] * x[i]
        out[j] = s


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


@numba.njit(cache=True)
def max_abs(x):
    """np.max(np.abs(x)) of a non-empty x, NaN included, without the temporary."""
    m = abs(x[0])
    for i in range(1, x.shape[0]):
        a = abs(x[i])
        if a > m or math.isnan(a):
            m = a
    return m
