"""The kernels' small products (drake_brake/kernel/linalg.py) and the in-place forms the
prediction's step uses (kernel/bang_bang.py's _into functions): the same numbers, bit for bit,
as the forms they replace (a dot product's loop per entry, the allocating functions), so the
compiled prediction stays the reference's to rounding (tests/test_kernel_varying_inertia.py)."""

import numba
import numpy as np
import pytest

from drake_brake.kernel import bang_bang
from drake_brake.kernel.chain import ChainDynamics
from drake_brake.kernel.linalg import max_abs, mtv, mtv_into, mv, mv_into
from drake_brake.scenario import load_scenario
from drake_brake.truth import payload_plant


def _dot_loops(A, x):
    """A @ x, each entry summed from 0.0 in index order (the order mv and mtv keep)."""
    out = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for j in range(A.shape[1]):
            out[i] += A[i, j] * x[j]
    return out


@numba.njit
def _products_into(A, x, y):
    out, out_t = np.full(A.shape[0], np.nan), np.full(A.shape[1], np.nan)
    mv_into(A, x, out)
    mtv_into(A, y, out_t)
    return out, out_t


@pytest.mark.parametrize("shape", [(1, 1), (3, 5), (4, 4), (7, 7), (9, 2), (2, 9)])
def test_products_sum_in_index_order(shape):
    rng = np.random.default_rng(sum(shape))
    A = rng.normal(size=shape) * 10.0 ** rng.uniform(-8, 8, size=shape)
    x, y = rng.normal(size=shape[1]), rng.normal(size=shape[0])
    out, out_t = _products_into(A, x, y)
    ref, ref_t = _dot_loops(A, x), _dot_loops(A.T, y)
    assert np.array_equal(out, ref) and np.array_equal(mv(A, x), ref)
    assert np.array_equal(out_t, ref_t) and np.array_equal(mtv(A, y), ref_t)
    np.testing.assert_allclose(out, A @ x, rtol=1e-12, atol=1e-12 * np.abs(A).sum())


@numba.njit
def _max_abs(x):
    return max_abs(x)


def test_max_abs_is_numpys():
    rng = np.random.default_rng(1)
    for x in (rng.normal(size=7), np.array([-3.0]), np.array([0.0, -0.0]), -np.arange(5.0)):
        assert _max_abs(x) == np.max(np.abs(x))
    for x in (np.array([np.nan, 1.0]), np.array([1.0, np.nan, 2.0]), np.array([2.0, np.nan])):
        assert np.isnan(_max_abs(x))
    assert _max_abs(np.array([1.0, -np.inf])) == np.inf


def _arm_states(n_states=6):
    scenario = load_scenario("sphere_real")
    model = ChainDynamics(payload_plant(scenario, 0.0))
    world = ChainDynamics(payload_plant(scenario, 3.0))
    rng = np.random.default_rng(7)
    n = model.chain.arrays[0].shape[0]
    states = [(rng.uniform(-2, 2, n), rng.uniform(-1.5, 1.5, n)) for _ in range(n_states)]
    return model.chain.arrays, world.chain.arrays, states


def _options(smoothing, has_world=False):
    """opts as CompiledVaryingInertia builds them (bang_bang.response's indices). The limits
    (law.limits) switch joints to τ_max from a gravity torque some of _arm_states reach."""
    box = np.array([88.0, 88.0, 50.0, 50.0, 50.0, 19.0, 19.0])
    limits = np.ascontiguousarray([box, 2.0 * box, box - [0.0, 60.0, 40.0, 30.0, 45.0, 17.0, 0.0]])
    return (limits, smoothing, 0.2, 0.001, 0.01, True, 0.01, has_world, has_world, 0.5)


@numba.njit
def _compensated_both(M, Cv, g, v, m_Q, Q, opts):
    u = np.empty(v.shape[0])
    bang_bang.compensated_into(
        M, Cv, g, v, m_Q, Q, opts[0], opts[1], opts[2], opts[3], u, np.empty((4, v.shape[0]))
    )
    return u, bang_bang.compensated(M, Cv, g, v, m_Q, Q, opts[0], opts[1], opts[2], opts[3])


@numba.njit
def _world_both(world, opts, q, v, mats, vecs, latch):
    n = q.shape[0]
    a = np.empty(n)
    done, rho = bang_bang.world_response_into(
        world, opts, q, v, mats, vecs, latch, True, a, np.empty((2, n, n)), np.empty((4, n))
    )
    _, a_ref, done_ref, rho_ref = bang_bang.response(
        world, opts, q, v, bang_bang.as_model(mats, vecs), latch, True
    )
    return a, done, rho, a_ref, done_ref, rho_ref


@pytest.mark.slow
@pytest.mark.parametrize("smoothing", [0, 1, 2])
def test_in_place_evaluation_is_the_allocating_one(smoothing):
    """evaluation/model_terms (model_terms_into), compensated_into and world_response_into give
    what the allocating forms give, bit for bit, on the arm's states."""
    chain, world, states = _arm_states()
    for q, v in states:
        opts = _options(smoothing)
        M, Cv, g, m_Q, Q, u = bang_bang.model_terms(chain, opts, q, v)
        mats, vecs = bang_bang.evaluation(chain, opts, q, v)
        assert np.array_equal(mats[0], M) and np.array_equal(mats[1], Q)
        assert all(np.array_equal(a, b) for a, b in zip(vecs, (Cv, g, m_Q, u), strict=True))
        w_ref, Q_ref = bang_bang.eigh(M)
        assert np.array_equal(m_Q, w_ref) and np.array_equal(Q, Q_ref)
        u_into, u_ref = _compensated_both(M, Cv, g, v, m_Q, Q, opts)
        assert np.array_equal(u_into, u_ref) and np.array_equal(u_into, u)
        for latch in (True, False):
            a, done, rho, a_ref, done_ref, rho_ref = _world_both(
                world, _options(smoothing, True), q, v, mats, vecs, latch
            )
            assert np.array_equal(a, a_ref) and (done, rho) == (done_ref, rho_ref)
