"""The kernels' small eigensolver and SPD solves (drake_brake/kernel/eigen.py) against numpy's
LAPACK: eigenvalues to rounding of ‖A‖, eigenvectors by what defines them (A V = V Λ, Vᵀ V = I:
a vector's sign and a repeated eigenvalue's basis are LAPACK's choice, not a property)."""

import numpy as np
import pytest
import scipy.linalg

from drake_brake.kernel.bang_bang import largest_generalized_eigenvalue
from drake_brake.kernel.eigen import (
    cholesky_into,
    eigh,
    eigh_into,
    eigvalsh,
    forward_substitute,
    solve_spd,
)

TOL = 1e-13  # relative to ‖A‖: a few dozen roundings at n = 7


def _with_spectrum(rng, lam):
    """Q diag(λ) Qᵀ, Q a random rotation, symmetrised exactly."""
    Q, _ = np.linalg.qr(rng.normal(size=(lam.size, lam.size)))
    A = (Q * lam) @ Q.T
    return 0.5 * (A + A.T)


def _random_spd(rng, n):
    """Condition numbers from 1 to 1e6, the arm's (~1e2–1e3) among them."""
    lam = np.exp(rng.uniform(0.0, np.log(1e6), n)) * rng.uniform(1e-3, 1e2)
    return _with_spectrum(rng, lam)


def _assert_eigh(A):
    w, V = eigh(A)
    w_ref = np.linalg.eigh(A)[0]
    scale = max(float(np.max(np.abs(w_ref))), np.finfo(float).tiny)
    assert w.shape == w_ref.shape and V.shape == A.shape and V.flags.c_contiguous
    assert np.all(np.diff(w) >= 0.0)
    np.testing.assert_allclose(w, w_ref, rtol=0, atol=TOL * scale)
    np.testing.assert_allclose(A @ V, V * w, rtol=0, atol=TOL * scale)
    np.testing.assert_allclose(V.T @ V, np.eye(A.shape[0]), rtol=0, atol=TOL)
    return w, V


@pytest.mark.parametrize("n", [1, 2, 3, 6, 7, 8])
def test_eigh_matches_lapack_on_random_spd(n):
    rng = np.random.default_rng(n)
    for _ in range(300):
        _assert_eigh(_random_spd(rng, n))


def test_eigh_matches_lapack_on_symmetric_indefinite():
    rng = np.random.default_rng(1)
    for _ in range(300):
        X = rng.normal(size=(7, 7))
        _assert_eigh(X + X.T)


def test_eigh_matches_lapack_on_the_arms_mass_matrices(robot, dynamics, random_states):
    for q, v in random_states(robot, 200, seed=3):
        M = dynamics.terms(q, v)[0]
        w, V = _assert_eigh(M)
        # Not each eigenvalue to its own relative rounding: M's span ~1e4 (7e-5 to 1.4 kg·m²),
        # and neither LAPACK's QL nor this one is relatively accurate below ‖M‖·ε.
        # The same mode as LAPACK's, its sign aside: the arm's eigenvalues are apart.
        V_ref = np.linalg.eigh(M)[1]
        np.testing.assert_allclose(np.abs(np.sum(V * V_ref, axis=0)), 1.0, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "lam",
    [
        [1.0, 1.0, 1.0, 2.0, 2.0, 3.0, 1e-3],
        [5.0] * 7,
        [1.0, 1.0 + 1e-12, 1.0 + 2e-12, 4.0, 4.0 + 1e-14, 0.5, 0.5],
        [1e-8, 1e-8, 1.0, 1.0, 1.0, 1.0, 1e2],
        [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
    ],
)
def test_eigh_repeated_and_close_eigenvalues(lam):
    rng = np.random.default_rng(7)
    for _ in range(100):
        _assert_eigh(_with_spectrum(rng, np.array(lam)))


def test_eigh_structured_matrices():
    """Already diagonal, tridiagonal, block diagonal, zero: tred2's rows with nothing to reduce."""
    rng = np.random.default_rng(2)
    d = rng.uniform(0.1, 3.0, 7)
    off = rng.uniform(-1.0, 1.0, 6)
    block = np.zeros((7, 7))
    block[:3, :3] = _random_spd(rng, 3)
    block[3:, 3:] = _random_spd(rng, 4)
    cases = [np.diag(d), np.diag(d) + np.diag(off, 1) + np.diag(off, -1), block, np.zeros((7, 7))]
    cases += [np.diag(d)[::-1, ::-1].copy(), np.ones((7, 7))]
    for A in cases:
        _assert_eigh(A)


@pytest.mark.parametrize("graded", ["large_first", "large_last"])
def test_eigh_reads_the_lower_triangle_only(graded):
    """As LAPACK's (UPLO = 'L', np.linalg.eigh's default), whichever end eigh starts from (it
    reverses a matrix whose large entries come first, as a serial arm's mass matrix)."""
    rng = np.random.default_rng(4)
    A = _random_spd(rng, 7)
    s = np.geomspace(10.0, 0.1, 7) if graded == "large_first" else np.geomspace(0.1, 10.0, 7)
    A = s[:, None] * A * s[None, :]
    B = A + np.triu(rng.normal(size=(7, 7)), 1)
    w, V = eigh(B)
    np.testing.assert_array_equal(w, eigh(A)[0])
    np.testing.assert_array_equal(V, eigh(A)[1])
    _assert_eigh(A)


def test_eigh_into_and_eigvalsh_are_eigh():
    rng = np.random.default_rng(5)
    A = _random_spd(rng, 7)
    w, V = eigh(A)
    w2, V2, e = np.full(7, np.nan), np.full((7, 7), np.nan), np.full(7, np.nan)
    eigh_into(A, w2, V2, e)
    np.testing.assert_array_equal(w, w2)
    np.testing.assert_array_equal(V, V2)
    np.testing.assert_array_equal(w, eigvalsh(A))
    np.testing.assert_array_equal(eigh(np.asfortranarray(A))[0], w)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_eigh_raises_where_numba_linalg_does(bad):
    A = np.eye(7)
    A[3, 2] = bad
    with pytest.raises(np.linalg.LinAlgError):
        eigh(A)


def test_solve_spd_matches_lapack():
    rng = np.random.default_rng(6)
    for n in (1, 2, 7):
        for _ in range(300):
            A = _random_spd(rng, n)
            b = rng.normal(size=n)
            x_ref = np.linalg.solve(A, b)
            bound = 1e-14 * np.linalg.cond(A) * np.max(np.abs(x_ref))
            np.testing.assert_allclose(solve_spd(A, b), x_ref, rtol=0, atol=bound)


def test_solve_spd_on_the_arms_mass_matrices(robot, dynamics, random_states):
    rng = np.random.default_rng(8)
    for q, v in random_states(robot, 200, seed=4):
        M = dynamics.terms(q, v)[0]
        b = rng.normal(size=robot.n) * 50.0
        np.testing.assert_allclose(solve_spd(M, b), np.linalg.solve(M, b), rtol=1e-12, atol=0)


def test_cholesky_factor_and_triangular_solve():
    rng = np.random.default_rng(9)
    A = _random_spd(rng, 7)
    L = np.zeros((7, 7))
    assert cholesky_into(A, L)
    np.testing.assert_allclose(L, np.linalg.cholesky(A), rtol=0, atol=1e-13 * np.max(np.abs(L)))
    B = rng.normal(size=(7, 4))
    np.testing.assert_allclose(
        forward_substitute(L, B), scipy.linalg.solve_triangular(L, B, lower=True), rtol=1e-12
    )


@pytest.mark.parametrize("bad", [-1.0, 0.0, np.nan])
def test_solve_spd_refuses_a_matrix_not_positive_definite(bad):
    A = np.eye(7)
    A[4, 4] = bad
    with pytest.raises(np.linalg.LinAlgError):
        solve_spd(A, np.ones(7))


def test_largest_generalized_eigenvalue_matches_dsygvd(robot, dynamics, random_states):
    """ρ = λ_max(M_w⁻¹ M) of the world-arm predictor, as dynamics.py's dsygvd."""
    states = random_states(robot, 40, seed=5)
    for (q, v), (q_w, v_w) in zip(states[:20], states[20:], strict=True):
        A, B = dynamics.terms(q, v)[0], dynamics.terms(q_w, v_w)[0]
        ref = scipy.linalg.eigh(A, B, eigvals_only=True)[-1]
        assert largest_generalized_eigenvalue(A, B) == pytest.approx(ref, rel=1e-12)
