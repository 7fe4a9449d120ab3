"""Small matrix–vector products for the kernels: loops, cheaper than a BLAS call at n = 7, and
summed in a fixed order (the same rounding in every kernel); and np.linalg.eigh's LAPACK call
without numba's per-call workspace query."""

from __future__ import annotations

import math

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types
from numba.extending import get_cython_function_address

# The LAPACK routine numba's np.linalg.eigh calls (scipy's dsyevd), registered under a name of
# ours: compiled code refers to it by name, so the on-disk cache stays valid across processes
# (a ctypes pointer would be baked in as an address and make every caller uncacheable).
llvm.add_symbol(
    "drake_brake_dsyevd", get_cython_function_address("scipy.linalg.cython_lapack", "dsyevd")
)
_dsyevd = types.ExternalFunction("drake_brake_dsyevd", types.void(*([types.voidptr] * 11)))
_V, _L = ord("V"), ord("L")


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


@numba.njit(cache=True)
def eigh(a):
    """np.linalg.eigh(a) as numba computes it — the same dsyevd on the same (lower) triangle,
    (w, Q) with Q Fortran-ordered, its errors raised — minus its workspace query (a second
    LAPACK call) and extra passes: about 0.5 µs of 4 at n = 7, the kernels make 10–30 a tick. The
    workspace is at least the query's optimum (1 + 6n + 2n², or 2n + n·nb with DSYTRD's block
    nb ≤ 64), which selects the same code paths, hence the same numbers
    (tests/test_kernel_chain.py compares them bit for bit)."""
    n = a.shape[0]
    buf = np.empty((n, n))  # buf[j, i] = a[i, j]: a in Fortran order
    for i in range(n):
        for j in range(n):
            x = a[i, j]
            if not math.isfinite(x):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
            buf[j, i] = x
    w = np.empty(n)
    lwork = max(1 + 6 * n + 2 * n * n, 2 * n + 64 * n)
    work, iwork = np.empty(lwork), np.empty(3 + 5 * n, dtype=np.int32)
    ints = np.array([n, lwork, 3 + 5 * n, 0], dtype=np.int32)  # n = lda, lwork, liwork, info
    chars = np.array([_V, _L], dtype=np.uint8)
    if n:
        _dsyevd(
            chars[0:].ctypes, chars[1:].ctypes, ints[0:].ctypes, buf.ctypes, ints[0:].ctypes,
            w.ctypes, work.ctypes, ints[1:].ctypes, iwork.ctypes, ints[2:].ctypes,
            ints[3:].ctypes,
        )  # fmt: skip
    if ints[3] > 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    return w, buf.T
