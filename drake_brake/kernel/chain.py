"""M(q), C(q, v)v + D v and g(q) of a tree of revolute joints, compiled (numba), for prediction
loops that run whole inside njit code.

`chain_from_plant` reads the tree out of a finalized MultibodyPlant once; `chain_terms` then
evaluates the terms with no call back into Python: CRBA for M, RNEA (q̈ = 0, no gravity) for
C(q, v)v, and the composite masses' moments for g, all in world-frame spatial vectors about the
world origin W_o (Featherstone), where a joint's motion subspace needs no per-body transform.

The conventions are Dynamics.terms' (drake_brake/dynamics.py): M includes the actuators'
reflected rotor inertia on its diagonal (as CalcMassMatrix does), Cv = C(q, v)v + D v with the
joints' viscous damping D, and g = −CalcGravityGeneralizedForces, so M q̈ + Cv + g = τ.
`ChainDynamics` stands in for Dynamics and checks itself against Drake when built: an extraction
mistake refuses the kernel (KernelUnsupported) instead of predicting wrong.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, RevoluteJoint, WeldJoint

from drake_brake.dynamics import Dynamics, check_finite_state
from drake_brake.errors import DrakeBrakeError
from drake_brake.kernel.eigen import cholesky_into, cholesky_solve_into

VALIDATION_TOLERANCE = 1e-9  # relative to 1 + max |Drake's value| of each term
VALIDATION_SPEED = 2.0  # rad/s: the validation's velocities are uniform in ±this


class KernelUnsupported(DrakeBrakeError):
    """The plant is not one the compiled kernel models (or the kernel disagrees with Drake on
    it): use the Python reference (Dynamics) instead."""


@dataclass(frozen=True, eq=False)
class Chain:
    """The tree of moving bodies, body k moved by the joint of velocity index k (parents first).

    Poses are 3×4 [R | p]. Body k is the joint's child body together with everything welded to
    it; X_WC = X_WP X_PF R(axis, q) X_MC, with P the parent body (the world for parent −1)."""

    n: int
    names: tuple[str, ...]  # the joints'
    parent: np.ndarray  # (n,) int64, −1: the world
    X_PF: np.ndarray  # (n, 3, 4) the joint's frame F on the parent body P (m)
    axis: np.ndarray  # (n, 3) unit joint axis, in F (and in M)
    X_MC: np.ndarray  # (n, 3, 4) the child body C in the joint's child frame M (m)
    mass: np.ndarray  # (n,) kg, of body k with its welded bodies
    p_CoCcm_C: np.ndarray  # (n, 3) m, their centre of mass
    I_CCcm_C: np.ndarray  # (n, 3, 3) kg·m², their rotational inertia about it
    reflected: np.ndarray  # (n,) kg·m², the actuators' ρ²·I_r
    damping: np.ndarray  # (n,) N·m·s/rad
    gravity: np.ndarray  # (3,) m/s², in world

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arguments chain_terms takes before (q, v, M, Cv, g)."""
        return (
            self.parent,
            self.X_PF,
            self.axis,
            self.X_MC,
            self.mass,
            self.p_CoCcm_C,
            self.I_CCcm_C,
            self.reflected,
            self.damping,
            self.gravity,
        )


# ---------------------------------------------------------------- extraction (Python, once)


def _check_joints(plant: MultibodyPlant) -> list:
    """The plant's joints, every one a weld or a 1-dof revolute joint (else KernelUnsupported)."""
    if not plant.is_finalized():
        raise KernelUnsupported("chain kernel: the plant must be finalized")
    joints = [plant.get_joint(index) for index in plant.GetJointIndices()]
    for joint in joints:
        revolute = isinstance(joint, RevoluteJoint) and joint.num_velocities() == 1
        if not (revolute or isinstance(joint, WeldJoint)):
            raise KernelUnsupported(
                f"chain kernel: joint '{joint.name()}' is a {joint.type_name()} joint "
                f"({joint.num_positions()} positions, {joint.num_velocities()} velocities); "
                "only revolute (1 dof) and weld joints are supported"
            )
    if plant.num_positions() != plant.num_velocities():
        raise KernelUnsupported(
            f"chain kernel: needs num_positions = num_velocities, got {plant.num_positions()} "
            f"and {plant.num_velocities()}"
        )
    return joints


def _groups(plant: MultibodyPlant, joints: list) -> tuple[dict, dict]:
    """(group of each body index, the revolute joint moving each group): a group is a body and
    everything welded to it; the world's group is −1, another's its joint's velocity index."""
    touching: dict[BodyIndex, list] = {}
    for joint in joints:
        for body in (joint.parent_body(), joint.child_body()):
            touching.setdefault(body.index(), []).append(joint)
    world = plant.world_body().index()
    group, moved_by, queue = {world: -1}, {}, [world]
    while queue:
        body = queue.pop(0)
        for joint in touching.get(body, []):
            parent, child = joint.parent_body().index(), joint.child_body().index()
            other = child if parent == body else parent
            if isinstance(joint, RevoluteJoint) and other == parent:
                if parent not in group:  # reached from its child's side
                    raise KernelUnsupported(
                        f"chain kernel: joint '{joint.name()}' (revolute) points towards the "
                        "world (its child body is the nearer one); not supported"
                    )
                continue
            target = joint.velocity_start() if isinstance(joint, RevoluteJoint) else group[body]
            if other in group:
                if group[other] != target:
                    raise KernelUnsupported(
                        f"chain kernel: joint '{joint.name()}' closes a kinematic loop"
                    )
                continue
            group[other] = target
            if isinstance(joint, RevoluteJoint):
                moved_by[target] = joint
            queue.append(other)
    return group, moved_by


def _pose(X) -> np.ndarray:
    """A RigidTransform as a 3×4 [R | p] array."""
    return np.hstack([X.rotation().matrix(), X.translation()[:, None]])


def _body_inertia(plant, context, joint, members: list) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, p_CoCcm_C, I_CCcm_C) of the joint's child body C with the bodies welded to it."""
    for index in members:
        instance = plant.get_body(index).model_instance()
        if not plant.is_gravity_enabled(instance):
            raise KernelUnsupported(
                f"chain kernel: gravity is disabled on model instance "
                f"'{plant.GetModelInstanceName(instance)}' (moved by joint '{joint.name()}')"
            )
    M_SCo_C = plant.CalcSpatialInertia(context, joint.child_body().body_frame(), members)
    p_CoScm_C = M_SCo_C.get_com()
    I_SScm_C = M_SCo_C.Shift(p_CoScm_C).CalcRotationalInertia().CopyToFullMatrix3()
    return M_SCo_C.get_mass(), p_CoScm_C, I_SScm_C


def _reflected_inertia(plant: MultibodyPlant, context) -> np.ndarray:
    """kg·m² per velocity: ρ²·I_r of the joint actuators, as CalcMassMatrix adds them."""
    reflected = np.zeros(plant.num_velocities())
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        joint = actuator.joint()
        if joint.num_velocities() == 1:
            reflected[joint.velocity_start()] += actuator.calc_reflected_inertia(context)
    return reflected


def _body(plant, context, moved_by: dict, k: int, parent: int, members: list) -> tuple:
    """(X_PF, axis, X_MC, mass, p_CoCcm_C, I_CCcm_C) of body k, whose parent body is moved by
    the joint of velocity `parent` (−1: the world)."""
    joint = moved_by[k]
    if parent >= k:
        raise KernelUnsupported(
            f"chain kernel: joint '{joint.name()}' (velocity {k}) hangs on the body of the "
            f"joint of velocity {parent}: the parents must come first"
        )
    frame_P = plant.world_frame() if parent < 0 else moved_by[parent].child_body().body_frame()
    # Both constant: F is welded to P's body, M to C (the default context's q is any).
    X_PF = plant.CalcRelativeTransform(context, frame_P, joint.frame_on_parent())
    X_CM = plant.CalcRelativeTransform(
        context, joint.child_body().body_frame(), joint.frame_on_child()
    )
    inertia = _body_inertia(plant, context, joint, members)
    return (_pose(X_PF), joint.revolute_axis(), _pose(X_CM.inverse()), *inertia)


def chain_from_plant(plant: MultibodyPlant) -> Chain:
    """The Chain of a finalized float plant of revolute and weld joints (its default context's
    parameters); KernelUnsupported for any other joint, naming it."""
    joints = _check_joints(plant)
    group, moved_by = _groups(plant, joints)
    n = plant.num_velocities()
    if n == 0:
        raise KernelUnsupported("chain kernel: the plant has no revolute joint")
    if sorted(moved_by) != list(range(n)) or len(group) != plant.num_bodies():
        raise KernelUnsupported(
            f"chain kernel: the revolute joints must move every body and hold all {n} "
            "velocities (a body not connected to the world?)"
        )
    context = plant.CreateDefaultContext()
    parent = [group[moved_by[k].parent_body().index()] for k in range(n)]
    members = [[b for b, owner in group.items() if owner == k] for k in range(n)]
    rows = [_body(plant, context, moved_by, k, parent[k], members[k]) for k in range(n)]
    X_PF, axis, X_MC, mass, p_CoCcm_C, I_CCcm_C = (
        np.ascontiguousarray(column, dtype=float) for column in zip(*rows, strict=True)
    )
    damping = [moved_by[k].GetDampingVector(context)[0] for k in range(n)]
    return Chain(
        n=n,
        names=tuple(moved_by[k].name() for k in range(n)),
        parent=np.array(parent, dtype=np.int64),
        X_PF=X_PF,
        axis=axis,
        X_MC=X_MC,
        mass=mass,
        p_CoCcm_C=p_CoCcm_C,
        I_CCcm_C=I_CCcm_C,
        reflected=_reflected_inertia(plant, context),
        damping=np.ascontiguousarray(damping, dtype=float),
        gravity=np.ascontiguousarray(plant.gravity_field().gravity_vector(), dtype=float),
    )


# ---------------------------------------------------------------- kernels (numba)

# The helpers are inlined into chain_terms (numba IR): one function to compile and optimize,
# which compiles faster, and runs a little faster, than calls between them.

# Rows of chain_terms' workspace w[k, row, :], body k's world-frame quantities (3-vectors).
_R = 0  # rows 0–2: R_WC
_P = 3  # p_WoCo_W (m)
_A = 4  # a_W: the joint axis (angular part of the motion subspace S_k)
_B = 5  # p_WoFo_W × a_W: S_k's linear part (the velocity of the point at W_o)
_I = 6  # rows 6–8: rotational inertia about W_o (kg·m²), the body's, then its subtree's
_H = 9  # first moment of mass about W_o (kg·m), body's then subtree's
_V = 10  # rows 10, 11: spatial velocity (ω; velocity of the point at W_o)
_AC = 12  # rows 12, 13: spatial acceleration at q̈ = 0, about W_o
_F = 14  # rows 14, 15: force needed for it (moment about W_o; force), body's then subtree's
_M = 16  # [mass (kg), 0, 0], body's then subtree's
_ROWS = 17


@numba.njit(cache=True, inline="always")
def _place(k, p, X_PF, axis, X_MC, q_k, w):
    """R_WC, p_WoCo_W and S_k of body k from its parent p's pose (−1: the world)."""
    c, s = math.cos(q_k), math.sin(q_k)
    t = 1.0 - c
    x, y, z = axis[k, 0], axis[k, 1], axis[k, 2]
    # R_FM = R(axis, q_k), Rodrigues' formula.
    r00, r01, r02 = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    r10, r11, r12 = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    r20, r21, r22 = t * x * z - s * y, t * y * z + s * x, c + t * z * z
    for i in range(3):
        f0 = f1 = f2 = 0.0  # row i of R_WF = R_WP R_PF
        o = 0.0 if p < 0 else w[p, _P, i]  # p_WoFo_W[i]
        for d in range(3):
            r = (1.0 if i == d else 0.0) if p < 0 else w[p, i, d]  # R_WP[i, d]
            f0 += r * X_PF[k, d, 0]
            f1 += r * X_PF[k, d, 1]
            f2 += r * X_PF[k, d, 2]
            o += r * X_PF[k, d, 3]
        w[k, _A, i] = f0 * x + f1 * y + f2 * z
        m0 = f0 * r00 + f1 * r10 + f2 * r20  # row i of R_WM = R_WF R_FM
        m1 = f0 * r01 + f1 * r11 + f2 * r21
        m2 = f0 * r02 + f1 * r12 + f2 * r22
        for j in range(3):
            w[k, i, j] = m0 * X_MC[k, 0, j] + m1 * X_MC[k, 1, j] + m2 * X_MC[k, 2, j]
        w[k, _P, i] = o + m0 * X_MC[k, 0, 3] + m1 * X_MC[k, 1, 3] + m2 * X_MC[k, 2, 3]
        w[k, _B, i] = o  # p_WoFo_W, until the cross product below
    o0, o1, o2 = w[k, _B, 0], w[k, _B, 1], w[k, _B, 2]
    a0, a1, a2 = w[k, _A, 0], w[k, _A, 1], w[k, _A, 2]
    w[k, _B, 0] = o1 * a2 - o2 * a1
    w[k, _B, 1] = o2 * a0 - o0 * a2
    w[k, _B, 2] = o0 * a1 - o1 * a0


@numba.njit(cache=True, inline="always")
def _inertia(k, mass, p_CoCcm_C, I_CCcm_C, w, s):
    """Body k's mass, first moment and rotational inertia about W_o, in world; s: scratch."""
    m = mass[k]
    for i in range(3):  # s = p_WoCcm_W
        s[i] = w[k, _P, i]
        for d in range(3):
            s[i] += w[k, i, d] * p_CoCcm_C[k, d]
        w[k, _H, i] = m * s[i]
    cc = s[0] * s[0] + s[1] * s[1] + s[2] * s[2]
    for i in range(3):
        for j in range(i, 3):
            e = 0.0  # (R_WC I_CCcm_C R_WCᵀ)[i, j]
            for d in range(3):
                r = 0.0
                for n in range(3):
                    r += I_CCcm_C[k, d, n] * w[k, j, n]
                e += w[k, i, d] * r
            e += m * ((cc if i == j else 0.0) - s[i] * s[j])  # parallel axes: to W_o
            w[k, _I + i, j] = e
            w[k, _I + j, i] = e
    w[k, _M, 0] = m
    w[k, _M, 1] = w[k, _M, 2] = 0.0  # summed into the parent's too


@numba.njit(cache=True, inline="always")
def _cross_into(w, k, row, a0, a1, a2, b0, b1, b2):
    """w[k, row] += a × b."""
    w[k, row, 0] += a1 * b2 - a2 * b1
    w[k, row, 1] += a2 * b0 - a0 * b2
    w[k, row, 2] += a0 * b1 - a1 * b0


@numba.njit(cache=True, inline="always")
def _motion(k, p, v_k, w):
    """Body k's spatial velocity V_k = V_p + S_k v_k and acceleration at q̈ = 0,
    A_k = A_p + V_k × S_k v_k (motion cross product)."""
    for r in range(2):
        for i in range(3):
            w[k, _V + r, i] = (0.0 if p < 0 else w[p, _V + r, i]) + w[k, _A + r, i] * v_k
            w[k, _AC + r, i] = 0.0 if p < 0 else w[p, _AC + r, i]
    o0, o1, o2 = w[k, _V, 0], w[k, _V, 1], w[k, _V, 2]
    u0, u1, u2 = w[k, _V + 1, 0], w[k, _V + 1, 1], w[k, _V + 1, 2]
    a0, a1, a2 = w[k, _A, 0] * v_k, w[k, _A, 1] * v_k, w[k, _A, 2] * v_k
    b0, b1, b2 = w[k, _B, 0] * v_k, w[k, _B, 1] * v_k, w[k, _B, 2] * v_k
    _cross_into(w, k, _AC, o0, o1, o2, a0, a1, a2)
    _cross_into(w, k, _AC + 1, o0, o1, o2, b0, b1, b2)
    _cross_into(w, k, _AC + 1, u0, u1, u2, a0, a1, a2)


@numba.njit(cache=True, inline="always")
def _apply(w, k, ang, lin, out):
    """out = I_k (ang; lin) of body k's (or its subtree's) spatial inertia in w, about W_o:
    (I ω + h × u; m u − h × ω)."""
    m, h0, h1, h2 = w[k, _M, 0], w[k, _H, 0], w[k, _H, 1], w[k, _H, 2]
    for i in range(3):
        out[i] = w[k, _I + i, 0] * ang[0] + w[k, _I + i, 1] * ang[1] + w[k, _I + i, 2] * ang[2]
        out[3 + i] = m * lin[i]
    out[0] += h1 * lin[2] - h2 * lin[1]
    out[1] += h2 * lin[0] - h0 * lin[2]
    out[2] += h0 * lin[1] - h1 * lin[0]
    out[3] -= h1 * ang[2] - h2 * ang[1]
    out[4] -= h2 * ang[0] - h0 * ang[2]
    out[5] -= h0 * ang[1] - h1 * ang[0]


@numba.njit(cache=True, inline="always")
def _force(k, w, s):
    """Body k's f_k = I_k A_k + V_k ×* (I_k V_k) (the force cross product), s: 6 scratch."""
    _apply(w, k, w[k, _V], w[k, _V + 1], s)  # momentum: L about W_o; linear p
    L0, L1, L2, p0, p1, p2 = s[0], s[1], s[2], s[3], s[4], s[5]
    _apply(w, k, w[k, _AC], w[k, _AC + 1], s)
    for i in range(6):
        w[k, _F + i // 3, i % 3] = s[i]
    o0, o1, o2 = w[k, _V, 0], w[k, _V, 1], w[k, _V, 2]
    u0, u1, u2 = w[k, _V + 1, 0], w[k, _V + 1, 1], w[k, _V + 1, 2]
    _cross_into(w, k, _F, o0, o1, o2, L0, L1, L2)
    _cross_into(w, k, _F, u0, u1, u2, p0, p1, p2)
    _cross_into(w, k, _F + 1, o0, o1, o2, p0, p1, p2)


@numba.njit(cache=True, inline="always")
def _backward(parent, reflected, damping, gravity, v, w, M, Cv, g, s):
    """Leaves to root: the subtrees' inertias and forces, then per joint k the bias torque
    S_kᵀ f_k, g_k = −S_kᵀ (h × g_W; m g_W) and M's column k, S_jᵀ I_k S_k for j = k and each
    ancestor j of k (CRBA)."""
    n = v.shape[0]
    gx, gy, gz = gravity[0], gravity[1], gravity[2]
    for k in range(n - 1, -1, -1):
        a0, a1, a2 = w[k, _A, 0], w[k, _A, 1], w[k, _A, 2]
        b0, b1, b2 = w[k, _B, 0], w[k, _B, 1], w[k, _B, 2]
        Cv[k] = (
            a0 * w[k, _F, 0] + a1 * w[k, _F, 1] + a2 * w[k, _F, 2]
            + b0 * w[k, _F + 1, 0] + b1 * w[k, _F + 1, 1] + b2 * w[k, _F + 1, 2]
            + damping[k] * v[k]
        )  # fmt: skip
        m, h0, h1, h2 = w[k, _M, 0], w[k, _H, 0], w[k, _H, 1], w[k, _H, 2]
        g[k] = -(
            a0 * (h1 * gz - h2 * gy) + a1 * (h2 * gx - h0 * gz) + a2 * (h0 * gy - h1 * gx)
            + m * (b0 * gx + b1 * gy + b2 * gz)
        )  # fmt: skip
        _apply(w, k, w[k, _A], w[k, _B], s)  # s = I_k S_k, the subtree's
        j = k
        while j >= 0:
            e = 0.0
            for i in range(3):
                e += w[j, _A, i] * s[i] + w[j, _B, i] * s[3 + i]
            M[k, j] = e
            M[j, k] = e
            j = parent[j]
        M[k, k] += reflected[k]
        p = parent[k]
        if p >= 0:
            for r in range(_I, _ROWS):
                if r < _V or r >= _F:  # inertia, first moment, force, mass
                    for i in range(3):
                        w[p, r, i] += w[k, r, i]


@numba.njit(cache=True)
def chain_terms(
    parent, X_PF, axis, X_MC, mass, p_CoCcm_C, I_CCcm_C, reflected, damping, gravity, q, v, M, Cv, g
):
    """Fills M (n, n), Cv (n,) and g (n,) at (q, v) as Dynamics.terms returns them: M(q) with
    the reflected inertias, C(q, v)v + D v, and g(q) = −(Drake's gravity force)."""
    n = q.shape[0]
    w = np.empty((n, _ROWS, 3))
    s = np.empty(6)
    for k in range(n):
        for j in range(n):
            M[k, j] = 0.0
    for k in range(n):
        p = parent[k]
        _place(k, p, X_PF, axis, X_MC, q[k], w)
        _inertia(k, mass, p_CoCcm_C, I_CCcm_C, w, s)
        _motion(k, p, v[k], w)
        _force(k, w, s)
    _backward(parent, reflected, damping, gravity, v, w, M, Cv, g, s)


@numba.njit(cache=True)
def frame_poses_into(parent, X_PF, axis, X_MC, q, body, X_CF, w, out):
    """out[f] = X_WF (3×4) of frames fixed on the chain's bodies at q: frame f on body body[f]
    (−1: the world) at X_CF[f] in it; w: a (n, _ROWS, 3) workspace (forward kinematics only,
    as chain_terms places its bodies)."""
    for k in range(q.shape[0]):
        _place(k, parent[k], X_PF, axis, X_MC, q[k], w)
    for f in range(body.shape[0]):
        k = body[f]
        for i in range(3):
            for j in range(4):
                if k < 0:
                    out[f, i, j] = X_CF[f, i, j]
                    continue
                e = w[k, _P, i] if j == 3 else 0.0
                for d in range(3):
                    e += w[k, i, d] * X_CF[f, d, j]
                out[f, i, j] = e


def body_groups(plant: MultibodyPlant) -> dict:
    """The chain body (velocity index; −1: the world) that moves each body index of the plant,
    welded bodies with the body they are welded to (chain_from_plant's grouping)."""
    return _groups(plant, _check_joints(plant))[0]


def workspace(chain: Chain) -> np.ndarray:
    """frame_poses_into's workspace for `chain`."""
    return np.empty((chain.n, _ROWS, 3))


@numba.njit(cache=True)
def _finite_terms(
    parent, X_PF, axis, X_MC, mass, p_CoCcm_C, I_CCcm_C, reflected, damping, gravity, q, v, M, Cv, g
):
    """chain_terms if q and v are finite (True), else False and nothing filled: the check in
    the compiled call, without np.isfinite's call overhead from Python."""
    for k in range(q.shape[0]):
        if not (math.isfinite(q[k]) and math.isfinite(v[k])):
            return False
    chain_terms(
        parent, X_PF, axis, X_MC, mass, p_CoCcm_C, I_CCcm_C, reflected, damping, gravity, q, v,
        M, Cv, g,
    )  # fmt: skip
    return True


# ---------------------------------------------------------------- the Python face


@numba.njit(cache=True)
def _derivative_into(chain, x, tau, M, Cv, g, L, out):
    """state_derivative into out, M, Cv, g and L (M's Cholesky factor) the workspace."""
    n = tau.shape[0]
    chain_terms(*chain, x[:n], x[n:], M, Cv, g)
    for i in range(n):
        out[i] = x[n + i]
        out[n + i] = tau[i] - Cv[i] - g[i]
    if not cholesky_into(M, L):
        raise np.linalg.LinAlgError("Matrix is not positive definite or not finite.")
    acc = out[n:]
    cholesky_solve_into(L, acc, acc)


@numba.njit(cache=True)
def state_derivative(chain, x, tau):
    """Dynamics.state_derivative: [q̇; M⁻¹(τ − C q̇ − g)] with chain = Chain.arrays."""
    n = tau.shape[0]
    out = np.empty(2 * n)
    M, L, Cv, g = np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n)
    _derivative_into(chain, x, tau, M, Cv, g, L, out)
    return out


@numba.njit(cache=True)
def rk4_step(chain, x, tau, h):
    """Dynamics.rk4_step: one classical Runge–Kutta 4 step under the constant torque τ. Each
    element is summed as x + h/6·(k1 + 2k2 + 2k3 + k4) in numpy's order, into one workspace:
    a dozen temporaries per stage would cost about as much as the terms' arithmetic."""
    n = tau.shape[0]
    M, L, Cv, g = np.empty((n, n)), np.empty((n, n)), np.empty(n), np.empty(n)
    k, y = np.empty((4, 2 * n)), np.empty(2 * n)
    _derivative_into(chain, x, tau, M, Cv, g, L, k[0])
    for stage, c in ((1, 0.5 * h), (2, 0.5 * h), (3, h)):
        for i in range(2 * n):
            y[i] = x[i] + c * k[stage - 1, i]
        _derivative_into(chain, y, tau, M, Cv, g, L, k[stage])
    out = np.empty(2 * n)
    w = h / 6.0
    for i in range(2 * n):
        out[i] = x[i] + w * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
    return out


def validate(chain: Chain, plant: MultibodyPlant, rng_seed: int = 0, states: int = 8) -> None:
    """KernelUnsupported, naming the term and its error, unless chain_terms matches Drake's
    Dynamics.terms to VALIDATION_TOLERANCE at `states` random states (q uniform within the
    position limits, infinite ones clipped to ±π; v uniform in ±VALIDATION_SPEED)."""
    reference = Dynamics(plant)
    lower = np.clip(plant.GetPositionLowerLimits(), -math.pi, math.pi)
    upper = np.clip(plant.GetPositionUpperLimits(), -math.pi, math.pi)
    rng = np.random.default_rng(rng_seed)
    n = chain.n
    M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
    for _ in range(states):
        q = rng.uniform(lower, upper)
        v = rng.uniform(-VALIDATION_SPEED, VALIDATION_SPEED, n)
        chain_terms(*chain.arrays, q, v, M, Cv, g)
        terms = zip(("M", "Cv", "g"), (M, Cv, g), reference.terms(q, v), strict=True)
        for name, ours, drakes in terms:
            error = float(np.max(np.abs(ours - drakes)))
            tolerance = VALIDATION_TOLERANCE * (1.0 + float(np.max(np.abs(drakes))))
            if not error <= tolerance:  # NaN fails too
                raise KernelUnsupported(
                    f"chain kernel: {name} differs from Drake's by {error:.3g} (tolerance "
                    f"{tolerance:.3g}) at q = {np.array2string(q, precision=3)} rad, "
                    f"v = {np.array2string(v, precision=3)} rad/s; the model is not one the "
                    "kernel reads right"
                )


class ChainDynamics:
    """Dynamics.terms through the compiled kernel: the same contract, checked against Drake
    when built (validate), so it can stand in for Dynamics where only the terms are used."""

    def __init__(self, plant: MultibodyPlant, *, rng_seed: int = 0, states: int = 8):
        self.chain = chain_from_plant(plant)
        validate(self.chain, plant, rng_seed=rng_seed, states=states)
        self.n = self.chain.n
        # N·m·s/rad per velocity, as Dynamics.damping.
        self.damping = self.chain.damping.copy()
        self.damping.flags.writeable = False
        self._arrays = self.chain.arrays
        self._shape = (self.n,)

    def terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M(q), C(q, v) v + D v, g(q)) in new arrays, as Dynamics.terms; DrakeBrakeError for a
        non-finite state (as there, though the kernel itself would only return NaN)."""
        q = np.ascontiguousarray(q, dtype=float)
        v = np.ascontiguousarray(v, dtype=float)
        if q.shape != self._shape or v.shape != self._shape:  # the kernel reads n of each
            raise DrakeBrakeError(
                f"dynamics: q and v must have shape {self._shape}, got {q.shape} and {v.shape}"
            )
        n = self.n
        M, Cv, g = np.empty((n, n)), np.empty(n), np.empty(n)
        if not _finite_terms(*self._arrays, q, v, M, Cv, g):
            check_finite_state(q, v)
        return M, Cv, g

    def rk4_step(self, x: np.ndarray, tau: np.ndarray, h: float) -> np.ndarray:
        """x after h s under the constant torque tau, as Dynamics.rk4_step (one RK4 step);
        DrakeBrakeError for a non-finite state."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (2 * self.n,) or not np.isfinite(x).all():
            n = self.n
            if x.shape != (2 * n,):
                raise DrakeBrakeError(f"dynamics: x must have shape ({2 * n},), got {x.shape}")
            check_finite_state(x[:n], x[n:])
        return rk4_step(self._arrays, x, np.ascontiguousarray(tau, dtype=float), float(h))


def compiled_terms(plant: MultibodyPlant):
    """(ChainDynamics, "compiled") — the same terms, compiled, checked against Drake's when built
    —, or (Dynamics, "python: why") for a plant this kernel does not cover: the one fallback rule
    of the systems and predictors that take compiled terms."""
    try:
        return ChainDynamics(plant), "compiled"
    except KernelUnsupported as e:
        return Dynamics(plant), f"python: {e}"
