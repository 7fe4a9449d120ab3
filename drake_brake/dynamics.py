"""The rigid-body terms the thesis uses (ch. 2): M(q), C(q, q̇)q̇, g(q), decoupling, torque box.

With these, M q̈ + C q̇ + g = τ, and with τ̃ = τ − C q̇ − g the arm is M q̈ = τ̃ (2.2).

A model with a drive train (e.g. models/lwr4plus_drive.urdf) brings two more terms, and both are
in here so that the braking laws and the predictors see the arm the plant simulates:
- reflected rotor inertia ρ²·I_r: Drake's CalcMassMatrix already adds it to M's diagonal;
- viscous joint damping D (URDF `<dynamics damping>`): Drake's continuous plant applies −D q̇ in
  its forward dynamics, but CalcBiasTerm leaves it out. `terms` adds D q̇ to C q̇, so the plant is
  M q̈ + (C q̇ + D q̇) + g = τ. The laws then "compensate" it like C q̇: the torque box
  ∓τ_max − C q̇ − D q̇ − g counts the damping's help as braking torque, the motor adds only what
  the law's ũ needs beyond it, and a prediction (M q̈ = ũ) holds as it does without damping.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from pydrake.multibody.plant import MultibodyPlant
from scipy.linalg import lapack

from drake_brake.errors import DrakeBrakeError


class Dynamics:
    """Evaluates M, C q̇ and g of a finalized plant on one context it owns (reused every call)."""

    def __init__(self, plant: MultibodyPlant):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self.n = plant.num_positions()
        # N·m·s/rad per velocity: the joints' viscous damping (their force is −d·v per velocity).
        self.damping = np.zeros(plant.num_velocities())
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            start, count = joint.velocity_start(), joint.num_velocities()
            if count:
                self.damping[start : start + count] = joint.GetDampingVector(self._context)
        self.damping.flags.writeable = False
        self._has_damping = bool(np.any(self.damping))

    @property
    def plant(self) -> MultibodyPlant:
        return self._plant

    def terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M(q), C(q, v) v + D v, g(q)); Drake's gravity force is −g in the thesis' sign
        convention, and D v is the joints' viscous damping (zero unless the model has any).
        DrakeBrakeError for a non-finite state: Drake's SetPositions would end the process
        (pydrake turns its failed assertion into SystemExit, which no fail-safe catches)."""
        plant, context = self._plant, self._context
        # One reduction for the hot path: a sum is finite only if every entry is (an overflow
        # to inf of finite entries refuses too: conservative).
        if not math.isfinite(float(np.add.reduce(q)) + float(np.add.reduce(v))):
            check_finite_state(q, v)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        M = plant.CalcMassMatrix(context)
        Cv = plant.CalcBiasTerm(context)
        if self._has_damping:
            Cv += self.damping * v
        g = plant.CalcGravityGeneralizedForces(context)
        np.negative(g, out=g)
        return M, Cv, g

    def state_derivative(self, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """[q̇; q̈] of the arm under the joint torque tau, q̈ = M⁻¹(τ − C q̇ − g) (1-dof joints:
        q̇ = v). The model's own terms, not the plant's forward dynamics: a plant registered
        with a SceneGraph would want geometry, and contact, for those."""
        n = self.n
        M, Cv, g = self.terms(x[:n], x[n:])
        return np.concatenate([x[n:], solve(M, tau - Cv - g)])

    def rk4_step(self, x: np.ndarray, tau: np.ndarray, h: float) -> np.ndarray:
        """x after h s under the constant torque tau: one classical Runge–Kutta 4 step."""
        f = self.state_derivative
        k1 = f(x, tau)
        k2 = f(x + 0.5 * h * k1, tau)
        k3 = f(x + 0.5 * h * k2, tau)
        k4 = f(x + h * k3, tau)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        check_finite_state(q, q)
        self._plant.SetPositions(self._context, q)
        return self._plant.CalcMassMatrix(self._context)


def check_finite_state(q: np.ndarray, v: np.ndarray) -> None:
    if not (np.isfinite(q).all() and np.isfinite(v).all()):
        raise DrakeBrakeError(f"dynamics: the state must be finite, got q = {q}, v = {v}")


try:  # numpy's own kernels, without np.linalg's Python wrappers' checks on every call
    from numpy.linalg._umath_linalg import eigh_lo as _eigh_lo
    from numpy.linalg._umath_linalg import solve1 as _solve1
except ImportError:  # pragma: no cover - another numpy layout: the public functions
    _eigh_lo = _solve1 = None


def solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve(M, b) for a square M and a vector b, the same result. The gufunc returns
    NaN where np.linalg.solve raises (singular M); then np.linalg.solve is asked, and raises."""
    if _solve1 is not None:
        x = _solve1(M, b, signature="dd->d")
        if math.isfinite(float(np.add.reduce(x))):
            return x
    return np.linalg.solve(M, b)


def largest_generalized_eigenvalue(A: np.ndarray, B: np.ndarray) -> float:
    """λ_max of A x = λ B x (A symmetric, B symmetric positive definite): LAPACK's dsygvd, as
    scipy.linalg.eigh(A, B, eigvals_only=True)[-1] (the same result) without its checks on
    every call; scipy's own call, which raises, when LAPACK reports a failure."""
    w, _, info = lapack.dsygvd(A, B, jobz="N")
    if info == 0:
        return float(w[-1])
    return float(scipy.linalg.eigh(A, B, eigvals_only=True)[-1])


def generalized_eigh(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(λ, Φ) of A φ = λ B φ (A symmetric, B symmetric positive definite), Φᵀ B Φ = I, λ
    ascending: LAPACK's dsygvd as scipy.linalg.eigh(A, B) (the same result) without its checks;
    scipy's own call, which raises, when LAPACK reports a failure."""
    w, V, info = lapack.dsygvd(A, B, jobz="V")
    if info == 0:
        return w, V
    return scipy.linalg.eigh(A, B)


def _eigh(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """np.linalg.eigh(M) of a real symmetric M (looked up per call: benchmarks/latency.py counts
    the calls). The gufunc returns NaN where np.linalg.eigh raises; then it is asked again."""
    if _eigh_lo is not None:
        w, Q = _eigh_lo(M, signature="d->dd")
        if math.isfinite(float(np.add.reduce(w))):
            return w, Q
    return np.linalg.eigh(M)


def decouple(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(m_Q, Q) with M = Q diag(m_Q) Qᵀ, Q orthogonal (§2.3); modal coordinates q_Q = Qᵀ q."""
    m_Q, Q = _eigh(M)
    return m_Q, Q


def torque_box(
    tau_max: np.ndarray, Cv: np.ndarray, g: np.ndarray, scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(ũ_min, ũ_max) = ∓ scale·τ_max − C q̇ − g: what is left for braking (§3.3.2).

    The scale applies to τ_max, so any ũ in the box keeps |τ| = |ũ + C q̇ + g| ≤ scale·τ_max.
    """
    if not 0.0 < scale <= 1.0:
        raise DrakeBrakeError(f"limit_scale must be in (0, 1], got {scale}")
    bias = Cv + g
    limit = scale * np.asarray(tau_max)
    return -limit - bias, limit - bias
