"""Small dense symmetric eigenproblems and SPD solves for the kernels, in loops: at n = 7 numba's
np.linalg.eigh and np.linalg.solve spend most of their time outside LAPACK's arithmetic (copies
to Fortran order, workspace queries and allocations, the call through its bindings).

eigh: Householder tridiagonalisation and implicit QL with the transformations accumulated
(EISPACK's tred2 and tql2, as JAMA writes them), the eigenvalues ascending and the orthonormal
eigenvectors as columns, as np.linalg.eigh; they agree with LAPACK's to rounding of ‖A‖, an
eigenvector's sign and the basis of a repeated eigenvalue's space aside. solve_spd: Cholesky's
factor and two triangular solves, for the mass matrix, symmetric positive definite.

Both raise np.linalg.LinAlgError where numba's np.linalg would (a non-finite matrix), and
solve_spd for a matrix Cholesky's factor does not exist for (not positive definite).
"""

from __future__ import annotations

import math

import numba
import numpy as np

EPS = 2.0**-52
MAX_SWEEPS = 60  # QL iterations per eigenvalue; two or three is the rule at n = 7


@numba.njit(cache=True, inline="always")
def _householder(V, d, e, i, h, scale):
    """tred2's step i: row i − 1's Householder reflection applied to V[:i, :i] (d its row,
    scaled; h its squared norm); e[i] the subdiagonal left, d[i] the reflection's h."""
    f = d[i - 1]
    g = math.sqrt(h)
    if f > 0.0:
        g = -g
    e[i] = scale * g
    h = h - f * g
    d[i - 1] = f - g
    for j in range(i):
        e[j] = 0.0
    for j in range(i):  # A·u, from the lower triangle of what is left
        f = d[j]
        V[j, i] = f
        g = e[j] + V[j, j] * f
        for k in range(j + 1, i):
            g += V[k, j] * d[k]
            e[k] += V[k, j] * f
        e[j] = g
    f = 0.0
    for j in range(i):
        e[j] /= h
        f += e[j] * d[j]
    hh = f / (h + h)
    for j in range(i):
        e[j] -= hh * d[j]
    for j in range(i):  # the rank-two update A − u·pᵀ − p·uᵀ
        f = d[j]
        g = e[j]
        for k in range(j, i):
            V[k, j] -= f * e[k] + g * d[k]
        d[j] = V[i - 1, j]
        V[i, j] = 0.0
    d[i] = h


@numba.njit(cache=True, inline="always")
def _accumulate(V, d):
    """tred2's last part: V the product of the reflections (their vectors in V's columns)."""
    n = V.shape[0]
    for i in range(n - 1):
        V[n - 1, i] = V[i, i]
        V[i, i] = 1.0
        h = d[i + 1]
        if h != 0.0:
            for k in range(i + 1):
                d[k] = V[k, i + 1] / h
            for j in range(i + 1):
                g = 0.0
                for k in range(i + 1):
                    g += V[k, i + 1] * V[k, j]
                for k in range(i + 1):
                    V[k, j] -= g * d[k]
        for k in range(i + 1):
            V[k, i + 1] = 0.0
    for j in range(n):
        d[j] = V[n - 1, j]
        V[n - 1, j] = 0.0
    V[n - 1, n - 1] = 1.0


@numba.njit(cache=True, inline="always")
def tridiagonalize(V, d, e):
    """tred2: V (holding the symmetric matrix, its lower triangle read) overwritten by the
    orthogonal Q of A = Q T Qᵀ, d T's diagonal, e[1:] its subdiagonal (e[0] = 0)."""
    n = V.shape[0]
    for j in range(n):
        d[j] = V[n - 1, j]
    for i in range(n - 1, 0, -1):
        scale = 0.0
        for k in range(i):
            scale += abs(d[k])
        if scale == 0.0:  # the row is already reduced
            e[i] = d[i - 1]
            for j in range(i):
                d[j] = V[i - 1, j]
                V[i, j] = 0.0
                V[j, i] = 0.0
            d[i] = 0.0
            continue
        h = 0.0
        for k in range(i):  # scaled against under- and overflow
            d[k] /= scale
            h += d[k] * d[k]
        _householder(V, d, e, i, h, scale)
    _accumulate(V, d)
    e[0] = 0.0


@numba.njit(cache=True, inline="always")
def _ql_sweep(W, d, e, lo, m):
    """One implicit QL iteration with Wilkinson's shift on the unreduced block d[lo : m + 1],
    its rotations applied to W's rows (the vectors: contiguous, the loop vectorised); returns
    the shift taken off d[lo:]."""
    n = W.shape[0]
    g = d[lo]
    p = (d[lo + 1] - g) / (2.0 * e[lo])
    r = math.sqrt(p * p + 1.0)
    if p < 0.0:
        r = -r
    d[lo] = e[lo] / (p + r)
    d[lo + 1] = e[lo] * (p + r)
    dl1 = d[lo + 1]
    shift = g - d[lo]
    for i in range(lo + 2, n):
        d[i] -= shift
    p = d[m]
    c = c2 = c3 = 1.0
    el1 = e[lo + 1]
    s = s2 = 0.0
    for i in range(m - 1, lo - 1, -1):
        c3 = c2
        c2 = c
        s2 = s
        g = c * e[i]
        h = c * p
        r = math.sqrt(p * p + e[i] * e[i])
        e[i + 1] = s * r
        s = e[i] / r
        c = p / r
        p = c * d[i] - s * g
        d[i + 1] = h + s * (c * g + s * d[i])
        for k in range(n):
            h = W[i + 1, k]
            W[i + 1, k] = s * W[i, k] + c * h
            W[i, k] = c * W[i, k] - s * h
    p = -s * s2 * c3 * el1 * e[lo] / dl1
    e[lo] = s * p
    d[lo] = c * p
    return shift


@numba.njit(cache=True, inline="always")
def tridiagonal_ql(W, d, e):
    """tql2: the tridiagonal (d, e[1:]) diagonalised, W (tridiagonalize's Qᵀ) turned into the
    eigenvectors as rows; d the eigenvalues, unsorted. False if one failed to converge."""
    n = W.shape[0]
    for i in range(1, n):
        e[i - 1] = e[i]
    e[n - 1] = 0.0
    f = 0.0
    tst1 = 0.0
    for lo in range(n):
        tst1 = max(tst1, abs(d[lo]) + abs(e[lo]))
        m = lo
        while m < n - 1 and not abs(e[m]) <= EPS * tst1:  # e[n − 1] = 0 ends it
            m += 1
        sweeps = 0
        while m > lo and abs(e[lo]) > EPS * tst1:
            if sweeps == MAX_SWEEPS:
                return False
            f += _ql_sweep(W, d, e, lo, m)
            sweeps += 1
        d[lo] += f
        e[lo] = 0.0
    return True


@numba.njit(cache=True, inline="always")
def _transpose(V):
    n = V.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            t = V[i, j]
            V[i, j] = V[j, i]
            V[j, i] = t


@numba.njit(cache=True, inline="always")
def _sort_ascending(W, d):
    """d ascending, W's rows along (selection sort: n swaps at most)."""
    n = d.shape[0]
    for i in range(n - 1):
        k = i
        p = d[i]
        for j in range(i + 1, n):
            if d[j] < p:
                k = j
                p = d[j]
        if k != i:
            d[k] = d[i]
            d[i] = p
            for j in range(n):
                t = W[i, j]
                W[i, j] = W[k, j]
                W[k, j] = t


@numba.njit(cache=True, inline="always")
def _load(A, V, flip):
    """V = A, or P A P with P the reversal (flip), from A's lower triangle either way."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            a = A[n - 1 - j, n - 1 - i] if flip else A[i, j]
            if not math.isfinite(a):
                raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
            V[i, j] = a
            V[j, i] = a


@numba.njit(cache=True, inline="always")
def _reverse_rows(V):
    n = V.shape[0]
    for i in range(n // 2):
        for j in range(n):
            t = V[i, j]
            V[i, j] = V[n - 1 - i, j]
            V[n - 1 - i, j] = t


@numba.njit(cache=True)
def eigh_into(A, w, V, e):
    """np.linalg.eigh(A) of a symmetric A (its lower triangle read) into w (n,) and V (n, n);
    e (n,) is workspace. Nothing allocated."""
    n = A.shape[0]
    if n == 0:
        return
    # QL converges in fewer sweeps with the large entries last: a serial arm's M is graded the
    # other way (the base's joints carry the whole arm), so it is flipped.
    flip = abs(A[0, 0]) > abs(A[n - 1, n - 1])
    _load(A, V, flip)
    tridiagonalize(V, w, e)
    _transpose(V)
    if not tridiagonal_ql(V, w, e):
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    _sort_ascending(V, w)
    _transpose(V)
    if flip:  # P A P = U Λ Uᵀ: A's vectors are P U
        _reverse_rows(V)


@numba.njit(cache=True)
def eigh(A):
    """np.linalg.eigh(A) of a small symmetric A: (eigenvalues ascending, eigenvectors as the
    columns of a C-ordered array)."""
    n = A.shape[0]
    w, V, e = np.empty(n), np.empty((n, n)), np.empty(n)
    eigh_into(A, w, V, e)
    return w, V


@numba.njit(cache=True)
def eigvalsh(A):
    """np.linalg.eigvalsh(A): eigh's eigenvalues (the vectors are accumulated anyway: at n = 7
    the rotations cost little beside the calls saved)."""
    return eigh(A)[0]


@numba.njit(cache=True)
def cholesky_into(A, L):
    """L, lower triangular, with L Lᵀ = A (A symmetric positive definite, its lower triangle
    read); L's upper triangle is left as it was. False if A is not positive definite (or not
    finite)."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:  # NaN too
            return False
        ljj = math.sqrt(s)
        L[j, j] = ljj
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / ljj
    return True


@numba.njit(cache=True)
def cholesky_solve_into(L, b, x):
    """x = (L Lᵀ)⁻¹ b by forward and back substitution; x may be b."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


@numba.njit(cache=True)
def forward_substitute(L, B):
    """L⁻¹ B for a lower triangular L and a matrix B, in a new C-ordered array."""
    n, m = B.shape
    X = np.empty((n, m))
    for j in range(m):
        for i in range(n):
            s = B[i, j]
            for k in range(i):
                s -= L[i, k] * X[k, j]
            X[i, j] = s / L[i, i]
    return X


@numba.njit(cache=True)
def solve_spd(A, b):
    """np.linalg.solve(A, b) for a symmetric positive definite A and a vector b, by Cholesky."""
    n = A.shape[0]
    L, x = np.empty((n, n)), np.empty(n)
    if not cholesky_into(A, L):
        raise np.linalg.LinAlgError("Matrix is not positive definite or not finite.")
    cholesky_solve_into(L, b, x)
    return x
