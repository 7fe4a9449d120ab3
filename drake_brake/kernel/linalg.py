"""Small matrix–vector products for the kernels: loops, cheaper than a BLAS call at n = 7, and
summed in a fixed order (the same rounding in every kernel). The eigendecomposition and SPD
solves are kernel/eigen.py's."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def mv(A, x):
    """A @ x."""
    n, m = A.shape
    out = np.zeros(n)
    for i in range(n):
        s = 0.0
        for j in range(m):
            s += A[i, j] * x[j]
        out[i] = s
    return out


@numba.njit(cache=True)
def mtv(A, x):
    """A.T @ x."""
    n, m = A.shape
    out = np.zeros(m)
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += A[i, j] * x[i]
        out[j] = s
    return out
