"""The varying-inertia prediction (prediction/varying_inertia.py, VaryingInertiaPredictor.predict)
as one compiled loop: its steps from kernel/bang_bang.py (simultaneous braking) or kernel/
damping.py (joint damping, no world arm), its terms from kernel/chain.py.

Python wraps it in CompiledVaryingInertia, built once per predictor (the chains extracted and
checked against Drake); tests/test_kernel_varying_inertia.py holds it to the Python reference.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from drake_brake.kernel.bang_bang import (
    MAX_INERTIA_RATIO,
    MIN_SAMPLES_PER_STEP,
    STEP_ROWS,
    at_rest_now,
    evaluation,
    law_options,
    midpoint_mix,
    midpoint_state,
    modal_rates_into,
    modal_response_into,
    model_terms_into,
    period_steps,
    step_samples,
    stop_times_into,
    uniform_rows,
    world_response_into,
)
from drake_brake.kernel.chain import chain_terms
from drake_brake.kernel.damping import OK, damping_motion
from drake_brake.kernel.limits import torque_limit
from drake_brake.kernel.linalg import max_abs

BANG_BANG, DAMPING = 0, 1  # the step a prediction takes (its law's propagation)


@numba.njit(cache=True)
def damping_step(chain, opts, damping, q, v, dt):
    """VaryingInertiaPredictor._damping_step: the damping motion over the step with the start's
    M and box ("midpoint": with those of its predicted middle); rows, at rest, status."""
    limits, smoothing, eps, period, step, midpoint, v_stop = opts[:7]
    n = q.shape[0]
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    chain_terms(*chain, q, v, M, Cv, g)
    if midpoint:
        bias, limit = Cv + g, torque_limit(limits, g)
        t, dq, V, _, status = damping_motion(
            M, -limit - bias, limit - bias, v, 0.5 * dt, damping, period, v_stop,
            smoothing, eps, step,
        )  # fmt: skip
        if status != OK:
            return t, dq, V, False, status
        chain_terms(*chain, q + dq[-1], V[-1].copy(), M, Cv, g)
    bias, limit = Cv + g, torque_limit(limits, g)
    return damping_motion(
        M, -limit - bias, limit - bias, v, dt, damping, period, v_stop, smoothing, eps,
        step,
    )  # fmt: skip


@numba.njit(cache=True)
def _grown(x, rows):
    """x with room for at least `rows` rows (its first rows kept)."""
    if x.shape[0] >= rows:
        return x
    shape = (2 * rows,) + x.shape[1:]
    y = np.empty(shape)
    y[: x.shape[0]] = x
    return y


@numba.njit(cache=True)
def _start(window, max_time, v_stop, q, v):
    """The rows' buffers with row 0 the state itself, and the stop time so far."""
    n = q.shape[0]
    cap = 1 + (int(math.ceil(max_time / window)) + 1) * MIN_SAMPLES_PER_STEP
    T, Dq, Vs = np.empty(cap), np.empty((cap, n)), np.empty((cap, n))
    T[0], Dq[0, :], Vs[0, :] = 0.0, 0.0, v
    return T, Dq, Vs, 0.0 if np.max(np.abs(v)) <= v_stop else math.inf


@numba.njit(cache=True)
def _append(T, Dq, Vs, rows, t, q, q0, t_rel, dq, V):
    """A step's rows (after its start at t, q) appended: the buffers and the row count."""
    k = t_rel.shape[0]
    T, Dq, Vs = _grown(T, rows + k), _grown(Dq, rows + k), _grown(Vs, rows + k)
    T[rows : rows + k] = t + t_rel
    Dq[rows : rows + k] = (q - q0) + dq
    Vs[rows : rows + k] = V
    return T, Dq, Vs, rows + k


@numba.njit(cache=True)
def _advanced(T, Dq, Vs, rows, t, q, v, q0, t_rel, dq, V):
    """A step's rows from bang_bang.py's allocating branches appended, (q, v) moved to its end
    in place: the buffers and the row count."""
    T, Dq, Vs, rows = _append(T, Dq, Vs, rows, t, q, q0, t_rel, dq, V)
    for j in range(q.shape[0]):
        q[j] = q[j] + dq[-1, j]
        v[j] = V[-1, j]
    return T, Dq, Vs, rows


@numba.njit(cache=True, inline="always")
def _rates(chain, world, opts, q, v, dt, mats, vecs, mid_mats, mid_vecs, W, w_mats, w_vecs):
    """_bang_bang_step's accelerations: q̈ at the start into W[0] and, unless the latch is done
    or the world far lighter (done, ρ returned: the caller's branches), the modal q̇, q̈ (the
    midpoint rule's) and the modes' stop times into W[1], W[2], W[3]. The evaluation at the
    start in (mats, vecs), the middle's into (mid_mats, mid_vecs) (model_terms_into's); w_mats,
    w_vecs: the world arm's workspace."""
    a, v_Q, a_Q, t_stop = W[0], W[1], W[2], W[3]
    Q = mats[1]
    done, ratio = False, 1.0
    if opts[7]:
        done, ratio = world_response_into(
            world, opts, q, v, mats, vecs, True, True, a, w_mats, w_vecs
        )
        if done or ratio > MAX_INERTIA_RATIO:
            return done, ratio
    else:
        modal_response_into(vecs[2], Q, vecs[3], a, W[6])
    modal_rates_into(Q, v, a, v_Q, a_Q, t_stop)
    if opts[5]:  # midpoint
        q_mid, v_mid, a_mid = W[6], W[7], W[8]
        t_mid = midpoint_state(q, Q, v_Q, a_Q, t_stop, dt, q_mid, v_mid, W[9:])
        model_terms_into(chain, opts, q_mid, v_mid, mid_mats, mid_vecs, W[9:])
        if opts[7]:
            world_response_into(
                world, opts, q_mid, v_mid, mid_mats, mid_vecs, False, False, a_mid, w_mats, w_vecs
            )
        else:
            modal_response_into(mid_vecs[2], mid_mats[1], mid_vecs[3], a_mid, W[9])
        midpoint_mix(opts[3], Q, mid_mats[1], a, a_mid, v_mid, a_Q, t_stop, t_mid, W[9:])
        stop_times_into(v_Q, a_Q, t_stop)
    return done, ratio


@numba.njit(cache=True, inline="always")
def _step(chain, world, opts, q, v, dt, mats, vecs, mid, W, buffers, rows, t, q0):
    """VaryingInertiaPredictor._bang_bang_step: its rows appended to buffers (T, Δq, q̇) after
    the step's start at t, (q, v) moved to its end in place: (buffers, rows, the step's length,
    at rest). (mats, vecs): the evaluation at (q, v); W (STEP_ROWS, n) and mid (the middle's
    evaluation, the world arm's: _rates' mid_mats, mid_vecs, w_mats, w_vecs) workspace. opts =
    (limits, smoothing, region_velocity, period, step, midpoint, v_stop, has_world,
    has_latch, rest_velocity)."""
    T, Dq, Vs = buffers
    done, ratio = _rates(
        chain, world, opts, q, v, dt, mats, vecs, mid[0], mid[1], W, mid[2], mid[3]
    )
    if done or (opts[7] and ratio > MAX_INERTIA_RATIO):  # rare: allocating
        if done:
            t_rel, dq, V, at_rest = at_rest_now(v)
        else:
            t_rel, dq, V, at_rest = period_steps(chain, world, opts, q, v, dt, mats[1], W[0].copy())
        T, Dq, Vs, rows = _advanced(T, Dq, Vs, rows, t, q, v, q0, t_rel, dq, V)
        return (T, Dq, Vs), rows, t_rel[-1], at_rest
    v_Q, a_Q, t_stop, off, dq_last = W[1], W[2], W[3], W[4], W[5]
    last = np.max(t_stop)
    span = last if last <= dt else dt
    k = step_samples(span, opts[4])
    T, Dq, Vs = _grown(T, rows + k), _grown(Dq, rows + k), _grown(Vs, rows + k)
    for j in range(q.shape[0]):
        off[j] = q[j] - q0[j]
    uniform_rows(mats[1], v_Q, a_Q, t_stop, span, k, t, off, T, Dq, Vs, rows, dq_last, W[6:])
    rows += k
    if last <= dt:  # every mode at rest within the step
        Vs[rows - 1, :] = 0.0
        at_rest = True
    else:
        at_rest = max_abs(Vs[rows - 1]) <= opts[6]
    for j in range(q.shape[0]):
        q[j] = q[j] + dq_last[j]
        v[j] = Vs[rows - 1, j]
    return (T, Dq, Vs), rows, span, at_rest


@numba.njit(cache=True)
def predict_bang_bang(chain, world, opts, window, max_time, q, v, first):
    """VaryingInertiaPredictor.predict's loop for a bang-bang law: rows (t, q, q̇) and the stop
    time (inf if still moving at max_time). first: the model's side of the evaluation at (q, v)
    (bang_bang.evaluation), which every path of a payload range shares. The workspace is
    allocated once per call, and the steps inlined here: at n = 7 an allocation, or an array
    handed to a call (its reference count), costs about as much as a mat-vec product."""
    T, Dq, Vs, stop = _start(window, max_time, opts[6], q, v)
    n = q.shape[0]
    mats, vecs = first[0].copy(), first[1].copy()  # overwritten at each step's start
    mid = np.empty((2, n, n)), np.empty((4, n)), np.empty((2, n, n)), np.empty((4, n))
    W = np.empty((STEP_ROWS, n))
    buffers, rows, q0, t = (T, Dq, Vs), 1, q.copy(), 0.0
    q, v = q.copy(), v.copy()  # moved in place
    while stop == math.inf and t < max_time - 1e-12:
        if rows > 1:
            model_terms_into(chain, opts, q, v, mats, vecs, W)
        buffers, rows, span, at_rest = _step(
            chain, world, opts, q, v, min(window, max_time - t), mats, vecs, mid, W, buffers,
            rows, t, q0,
        )  # fmt: skip
        t = t + span
        if at_rest:
            stop = t
    T, Dq, Vs = buffers
    return T[:rows].copy(), q0 + Dq[:rows], Vs[:rows].copy(), stop


@numba.njit(cache=True)
def _first_terms(chain, opts, q, v, needed):
    """evaluation at (q, v) where a path takes a step from there (needed), else arrays of the
    same types that no one reads: a path at rest takes none, and skips the evaluation."""
    if needed:
        return evaluation(chain, opts, q, v)
    n = q.shape[0]
    return np.empty((2, n, n)), np.empty((4, n))


@numba.njit(cache=True)
def _moves(opts, max_time, v):
    """Whether predict_bang_bang takes a step (its first evaluation is read)."""
    return np.max(np.abs(v)) > opts[6] and max_time - 1e-12 > 0.0


@numba.njit(cache=True)
def predict_path(chain, world, opts, window, max_time, q, v):
    """predict_bang_bang of one path."""
    first = _first_terms(chain, opts, q, v, _moves(opts, max_time, v))
    return predict_bang_bang(chain, world, opts, window, max_time, q, v, first)


@numba.njit(cache=True)
def predict_model_path(chain, opts, window, max_time, q, v):
    """predict_path on the model's own arm (no world arm: opts' has_world False), the chain
    handed over once: from Python each array argument costs its unboxing."""
    return predict_path(chain, chain, opts, window, max_time, q, v)


@numba.njit(cache=True)
def _zero_signs_differ(a, b):
    """Whether a and b (equal as numbers) differ in the sign of a zero: q + 0.0 turns −0.0 into
    +0.0, and the reference's end paths start from that."""
    for i in range(a.shape[0]):
        if a[i] == 0.0 and math.copysign(1.0, a[i]) != math.copysign(1.0, b[i]):
            return True
    return False


@numba.njit(cache=True)
def predict_range(chain, worlds, opts, window, max_time, q, v):
    """PayloadRangePredictor.predict over bang-bang paths of one model and law (worlds[i],
    opts[i]: path i's arm and options, path 0 the model's own), in one call: the paths' rows
    (t, q, q̇) concatenated, the longest stop time and where each path after the first starts.
    The ends start from path 0's row 0, as the reference hands them, and share its first
    evaluation of the model (the same numbers: the same state and law)."""
    moves = False
    for o in opts:
        moves = moves or _moves(o, max_time, v)
    first = _first_terms(chain, opts[0], q, v, moves)
    T, Qs, Vs, stop = predict_bang_bang(chain, worlds[0], opts[0], window, max_time, q, v, first)
    q_end, v_end = Qs[0].copy(), Vs[0].copy()
    if _zero_signs_differ(q_end, q):
        first = _first_terms(chain, opts[0], q_end, v_end, moves)
    paths = [(T, Qs, Vs)]
    for i in range(1, len(worlds)):
        path = predict_bang_bang(chain, worlds[i], opts[i], window, max_time, q_end, v_end, first)
        paths.append(path[:3])
        stop = max(stop, path[3])
    return _concatenated(paths) + (stop,)


@numba.njit(cache=True)
def _concatenated(paths):
    """The paths' rows one after another, and the row where each path after the first starts."""
    rows = 0
    for T, _, _ in paths:
        rows += T.shape[0]
    n = paths[0][1].shape[1]
    T_all, Q_all, V_all = np.empty(rows), np.empty((rows, n)), np.empty((rows, n))
    breaks = np.empty(len(paths) - 1, dtype=np.int64)
    start = 0
    for i, (T, Qs, Vs) in enumerate(paths):
        if i:
            breaks[i - 1] = start
        k = T.shape[0]
        T_all[start : start + k] = T
        Q_all[start : start + k] = Qs
        V_all[start : start + k] = Vs
        start += k
    return T_all, Q_all, V_all, breaks


@numba.njit(cache=True)
def predict_damping(chain, opts, damping, window, max_time, q, v):
    """predict_bang_bang for joint damping, and a status (damping.DIVERGING_HOLD: none)."""
    T, Dq, Vs, stop = _start(window, max_time, opts[6], q, v)
    rows, q0, t = 1, q.copy(), 0.0
    while stop == math.inf and t < max_time - 1e-12:
        dt = min(window, max_time - t)
        t_rel, dq, V, at_rest, status = damping_step(chain, opts, damping, q, v, dt)
        if status != OK:
            return T[:1], Dq[:1], Vs[:1], math.nan, status
        T, Dq, Vs, rows = _append(T, Dq, Vs, rows, t, q, q0, t_rel, dq, V)
        q, v, t = q + dq[-1], V[-1].copy(), t + t_rel[-1]
        if at_rest:
            stop = t
    return T[:rows].copy(), q0 + Dq[:rows], Vs[:rows].copy(), stop, OK


def warm_up_state(robot) -> tuple[np.ndarray, np.ndarray]:
    """A state within the limits, moving: for a first call at construction."""
    lim = robot.limits
    q = np.clip(0.5 * (lim.position_lower + lim.position_upper), -np.pi, np.pi)
    return q, 0.5 * np.asarray(lim.velocity, dtype=float)


class CompiledVaryingInertia:
    """VaryingInertiaPredictor's loop for one (robot, law, options), compiled: built once,
    called every tick. `world`: the plant of the arm the motion happens on (a payload range's
    end; bang-bang laws only), with `latch` the hold latch its path ends at."""

    def __init__(self, *, robot, law, step, midpoint, v_stop, max_time, world=None, latch=None):
        from drake_brake.kernel.chain import ChainDynamics

        damping = getattr(law, "damping", None)
        self._kind = BANG_BANG if damping is None else DAMPING
        self._chain = ChainDynamics(robot.plant).chain.arrays
        self._world = self._chain if world is None else ChainDynamics(world).chain.arrays
        self._damping = np.zeros(robot.n) if damping is None else np.asarray(damping, float)
        self._opts = (
            *law_options(law),
            float(step),
            bool(midpoint),
            float(v_stop),
            world is not None,
            latch is not None,
            float(latch.rest_velocity) if latch is not None else 0.0,
        )
        self._window = (2.0 if midpoint else 1.0) * float(step)
        self._max_time = float(max_time)
        self._warm_up = warm_up_state(robot)
        self(*self._warm_up)  # compiles, or loads the cache, now rather than at a tick

    def __call__(self, q: np.ndarray, v: np.ndarray):
        """(t, q, q̇ rows, stop time, status) from a checked state. (One loop per kind: a run
        compiles only its law's.)"""
        if self._kind == DAMPING:
            t, Q, V, stop, status = predict_damping(
                self._chain, self._opts, self._damping, self._window, self._max_time, q, v
            )
            return t, Q, V, float(stop), status
        if self._world is self._chain:
            t, Q, V, stop = predict_model_path(
                self._chain, self._opts, self._window, self._max_time, q, v
            )
        else:
            t, Q, V, stop = predict_path(
                self._chain, self._world, self._opts, self._window, self._max_time, q, v
            )
        return t, Q, V, float(stop), OK


class CompiledRange:
    """Paths of one model and law — a payload range's inner and end predictors, bang-bang laws —
    in one compiled call (predict_range) instead of one per path: a tick saves a dispatch, a
    Prediction and a concatenation per end, and the ends' first model evaluation. of() says
    whether the kernels qualify."""

    def __init__(self, kernels):
        self._chain = kernels[0]._chain
        self._worlds = tuple(k._world for k in kernels)
        self._opts = tuple(k._opts for k in kernels)
        self._window, self._max_time = kernels[0]._window, kernels[0]._max_time
        self(*kernels[0]._warm_up)

    @classmethod
    def of(cls, kernels) -> CompiledRange | None:
        """A CompiledRange of the kernels (CompiledVaryingInertia, the inner path's first), or
        None unless they are bang-bang paths of the same model, law, Δ and max_time."""
        head = kernels[0]
        for k in kernels:
            if not (
                isinstance(k, CompiledVaryingInertia)
                and k._kind == BANG_BANG
                and (k._window, k._max_time) == (head._window, head._max_time)
                and _same(k._chain, head._chain)
                and _same(k._opts[:4], head._opts[:4])  # what model_terms reads
            ):
                return None
        return cls(kernels) if len(kernels) > 1 else None

    def __call__(self, q: np.ndarray, v: np.ndarray):
        """(t, q, q̇ rows, stop time, breaks) from a checked state."""
        t, Q, V, breaks, stop = predict_range(
            self._chain, self._worlds, self._opts, self._window, self._max_time, q, v
        )
        return t, Q, V, float(stop), breaks


def _same(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
