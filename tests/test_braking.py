"""The pure braking laws (thesis ch. 3), BrakingParams, the law classes and their registry."""

import itertools

import numpy as np
import pytest
from scipy.stats import ortho_group

from drake_brake.braking import (
    LAWS,
    SMOOTHINGS,
    BrakingLaw,
    BrakingParams,
    Hypercube,
    JointDamping,
    Propagation,
    Simultaneous,
    align_modes,
    hypercube_braking,
    hypercube_scale,
    joint_damping,
    law_names,
    make_law,
    oscillation_check,
    register_law,
    simultaneous_braking,
    simultaneous_ratio,
    small_region,
)
from drake_brake.dynamics import decouple, torque_box
from drake_brake.errors import DrakeBrakeError
from drake_brake.robot import DEFAULT_MODEL, load_defaults  # noqa: E402

LWR_DAMPING = load_defaults(DEFAULT_MODEL).damping  # the LWR's own gains

TAU_MAX = np.array([176.0, 176, 100, 100, 100, 38, 38])
V_MAX = np.deg2rad([110.0, 110, 128, 128, 204, 184, 184])
DT = 0.001


def _law(params: BrakingParams, effort_limit=TAU_MAX, control_period=DT) -> BrakingLaw:
    return make_law(
        params,
        effort_limit=effort_limit,
        control_period=control_period,
        default_damping=LWR_DAMPING,
    )


def _spd(rng, eigenvalues) -> np.ndarray:
    R = ortho_group.rvs(len(eigenvalues), random_state=rng)
    M = R @ np.diag(eigenvalues) @ R.T
    return (M + M.T) / 2


def _box(rng, scale=0.5):
    """A torque box holding the origin, offset by a bias of up to 30 % of the limit."""
    limit = scale * TAU_MAX
    bias = rng.uniform(-0.3, 0.3, size=7) * limit
    return -limit - bias, limit - bias


# --- Algorithm 1: hypercube ---------------------------------------------------------------


def _brute_force_scale(Q, u_min, u_max) -> float:
    """The largest k ≤ 1 keeping Q·(k c) in the box for all 2ⁿ vertices c: Algorithm 1's loop."""
    k = 1.0
    for corner in itertools.product(*zip(u_min, u_max, strict=True)):
        image = Q @ np.array(corner)
        bound = np.where(image > 0, u_max, u_min)
        with np.errstate(divide="ignore"):
            k = min(k, np.min(np.where(image != 0, bound / image, np.inf)))
    return k


def test_hypercube_scale_equals_vertex_enumeration():
    rng = np.random.default_rng(0)
    for trial in range(30):
        Q = ortho_group.rvs(7, random_state=rng)
        u_min, u_max = _box(rng)
        if trial % 3 == 0:
            u_min, u_max = 5 * u_min, u_max  # lopsided boxes too
        k = hypercube_scale(Q, u_min, u_max)
        assert k == pytest.approx(_brute_force_scale(Q, u_min, u_max), rel=1e-12)
        # It is the largest: at k every vertex maps inside, at 1.001 k some vertex does not.
        corners = np.array(list(itertools.product(*zip(u_min, u_max, strict=True))))
        images = corners @ Q.T
        assert np.all((k * images <= u_max * (1 + 1e-12)) & (k * images >= u_min * (1 + 1e-12)))
        if k < 1:
            grown = 1.001 * k * images
            assert np.any((grown > u_max) | (grown < u_min))


def test_hypercube_scale_is_one_for_identity():
    rng = np.random.default_rng(1)
    assert hypercube_scale(np.eye(7), *_box(rng)) == 1.0


def test_hypercube_scale_zero_without_origin():
    u_min, u_max = -np.ones(7), np.ones(7)
    u_min[3] = 0.5  # joint 4 can only push one way: no hypercube around 0
    assert hypercube_scale(np.eye(7), u_min, u_max) == 0.0


def test_without_a_hypercube_the_law_brakes_along_simultaneous_brakings_direction():
    """Where the box does not hold zero (C q̇ + g beyond the limit on a joint, even τ_max: k = 0)
    hypercube braking takes simultaneous braking's torque, clipped to the box, rather than none."""
    rng = np.random.default_rng(33)
    M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
    m_Q, Q = align_modes(*decouple(M))
    v = rng.uniform(-V_MAX, V_MAX)
    u_min, u_max = _box(rng)
    u_min[1], u_max[1] = 5.0, 60.0  # the shoulder can only push up
    assert hypercube_scale(Q, u_min, u_max) == 0.0
    u = hypercube_braking(m_Q, Q, v, u_min, u_max)
    np.testing.assert_allclose(u, simultaneous_braking(M, v, u_min, u_max), rtol=1e-12, atol=1e-9)
    assert np.any(u != 0.0)


def test_align_modes_gives_identity_for_diagonal_mass():
    rng = np.random.default_rng(2)
    diagonal = rng.permutation([2.0, 1.1, 0.36, 0.11, 7.8e-3, 3.4e-3, 7e-5])
    m_Q, Q = align_modes(*decouple(np.diag(diagonal)))
    np.testing.assert_array_equal(Q, np.eye(7))
    np.testing.assert_array_equal(m_Q, diagonal)


def test_align_modes_keeps_the_decomposition():
    rng = np.random.default_rng(3)
    M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
    m_Q, Q = align_modes(*decouple(M))
    np.testing.assert_allclose(Q @ np.diag(m_Q) @ Q.T, M, atol=1e-14)
    assert np.all(np.diag(Q) > 0)
    # The pairing of modes to joints puts the most weight on the diagonal of all 7! pairings.
    _, Q_eigh = decouple(M)
    best = max(np.abs(Q_eigh[range(7), perm]).sum() for perm in itertools.permutations(range(7)))
    assert np.trace(Q) == pytest.approx(best, rel=1e-12)


def test_hypercube_braking_is_modal_bang_bang():
    rng = np.random.default_rng(4)
    for _ in range(10):
        M = _spd(rng, rng.uniform(0.1, 2.0, 7))
        m_Q, Q = align_modes(*decouple(M))
        u_min, u_max = _box(rng)
        v = rng.uniform(-V_MAX, V_MAX)
        v[2] = 0.0
        u = hypercube_braking(m_Q, Q, v, u_min, u_max)
        k = hypercube_scale(Q, u_min, u_max)
        v_Q = Q.T @ v
        expected_Q = np.where(v_Q > 0, k * u_min, k * u_max)
        np.testing.assert_allclose(Q.T @ u, expected_Q, rtol=1e-12, atol=1e-12)
        assert np.all((u <= u_max * (1 + 1e-12)) & (u >= u_min * (1 + 1e-12)))
    # A modal coordinate at rest gets no torque.
    u = hypercube_braking(np.ones(7), np.eye(7), np.zeros(7), -np.ones(7), np.ones(7))
    np.testing.assert_array_equal(u, np.zeros(7))


# --- Algorithm 2: simultaneous ------------------------------------------------------------


def test_simultaneous_puts_exactly_one_joint_at_its_bound():
    rng = np.random.default_rng(5)
    for _ in range(50):
        M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
        v = rng.uniform(-V_MAX, V_MAX)
        u_min, u_max = _box(rng)
        u = simultaneous_braking(M, v, u_min, u_max)
        # Direction −M q̇ (3.7) ...
        tau_base = -M @ v
        r = simultaneous_ratio(tau_base, u_min, u_max)
        assert r > 0
        np.testing.assert_allclose(u, r * tau_base, rtol=1e-15)
        # ... scaled until exactly one joint reaches its bound.
        bound = np.where(u > 0, u_max, u_min)
        ratio = u / bound
        assert np.all(ratio <= 1 + 1e-12)
        assert np.count_nonzero(np.isclose(ratio, 1.0, rtol=0, atol=1e-12)) == 1


def test_simultaneous_ratio_edge_cases():
    u_min, u_max = -np.ones(3), np.ones(3)
    assert simultaneous_ratio(np.zeros(3), u_min, u_max) == 0.0
    assert simultaneous_ratio(np.array([2.0, 0.0, -0.5]), u_min, u_max) == 0.5
    # A box without the origin in one joint: that joint is left to the caller's clip, the others
    # still get the ratio that fits them.
    assert simultaneous_ratio(np.array([1.0, 1.0, 1.0]), u_min, np.array([1, -0.1, 1])) == 1.0
    assert simultaneous_ratio(np.array([1.0, 1.0]), -np.ones(2), np.array([-0.3, -0.2])) == 0.0


@pytest.mark.parametrize("controller", ["simultaneous", "hypercube"])
def test_bang_bang_laws_still_brake_when_gravity_exceeds_the_scaled_limit(controller):
    """Condition (3.10) fails for joint 2 (its box lies above zero): every other moving joint
    must still brake, and ũ stays in the box."""
    M = np.diag([1.0, 2.0, 0.5])
    v = np.array([1.5, 0.0, -1.0])
    u_min, u_max = np.array([-10.0, 3.0, -5.0]), np.array([10.0, 20.0, 5.0])
    law = _law(BrakingParams(controller=controller, smoothing="none"), np.full(3, 50.0))
    u = law.compensated(M, v, u_min, u_max)
    assert np.all(u >= u_min) and np.all(u <= u_max)
    assert u[0] < -1.0 and u[2] > 1.0  # joints 1 and 3 brake hard
    assert u[1] == pytest.approx(3.0)  # joint 2 gets the bound nearest to zero


# --- Smoothings ---------------------------------------------------------------------------


def test_oscillation_check_stops_crossing_modes_in_one_period():
    rng = np.random.default_rng(6)
    M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
    m_Q, Q = decouple(M)
    v_Q = rng.uniform(0.1, 1.0, 7) * rng.choice([-1, 1], 7)
    v_Q[6] = 0.0  # at rest, and (below) without torque
    p_Q = m_Q * v_Q
    # Modal torques opposing the motion; |p/u| (time to rest) below dt for modes 0, 2, 4.
    arrive = np.array([0.3, 5.0, 0.9, 2.0, 0.999, 40.0, 1.0]) * DT
    u_Q = -np.divide(p_Q, arrive, out=np.zeros(7), where=v_Q != 0)
    out_Q = Q.T @ oscillation_check(Q @ u_Q, m_Q, Q, Q @ v_Q, DT)
    crossing = np.array([True, False, True, False, True, False, True])
    np.testing.assert_allclose(out_Q[crossing], -p_Q[crossing] / DT, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(out_Q[~crossing], u_Q[~crossing], rtol=1e-9)
    assert out_Q[6] == pytest.approx(0.0, abs=1e-12)
    # The replaced torque brings those modes exactly to rest after one period.
    np.testing.assert_allclose((v_Q + DT * out_Q / m_Q)[crossing], 0.0, atol=1e-9)


def test_small_region_fades_linearly():
    """One factor max_i |q̇_i|/ε for all joints (keeps the direction of ũ), 1 outside ε."""
    eps = 0.2
    rng = np.random.default_rng(7)
    u = rng.uniform(-10, 10, 7)
    for fastest, factor in [(0.5, 1.0), (0.2, 1.0), (0.15, 0.75), (0.05, 0.25), (0.0, 0.0)]:
        v = rng.uniform(-1, 1, 7)
        v *= fastest / np.max(np.abs(v)) if fastest else 0.0
        np.testing.assert_allclose(small_region(u, v, eps), factor * u, rtol=1e-12)
    # Linear in between: halving the fastest joint's speed halves the torque.
    v = np.array([0.1, -0.02, 0, 0, 0.03, 0, 0])
    np.testing.assert_allclose(small_region(u, v / 2, eps), small_region(u, v, eps) / 2)


def test_joint_damping_saturates_to_the_box():
    damping = np.array([46.0, 76, 14, 16, 0.3, 0.14, 0.0028])
    u_min, u_max = -np.full(7, 20.0), np.full(7, 10.0)
    v = np.array([0.1, -0.1, 1.0, -1.0, 1.0, 100.0, -1000.0])
    u = joint_damping(v, damping, u_min, u_max)
    np.testing.assert_allclose(u, [-4.6, 7.6, -14.0, 10.0, -0.3, -14.0, 2.8])
    assert np.all((u >= u_min) & (u <= u_max))
    np.testing.assert_array_equal(joint_damping(np.full(7, 1e4), damping, u_min, u_max), u_min)


# --- BrakingParams ------------------------------------------------------------------------


def test_params_defaults():
    p = BrakingParams()
    assert (p.controller, p.smoothing, p.limit_scale, p.damping) == (
        "simultaneous",
        "oscillation_check",
        0.5,
        [],
    )
    assert p.validate() is p


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"controller": "pid"}, r"braking\.controller: unknown 'pid'; allowed: joint_damping"),
        ({"smoothing": "spline"}, r"braking\.smoothing: unknown 'spline'; allowed: none"),
        ({"limit_scale": 0.0}, r"braking\.limit_scale must be in \(0, 1\], got 0\.0"),
        ({"limit_scale": -0.1}, r"braking\.limit_scale must be in \(0, 1\], got -0\.1"),
        ({"limit_scale": 1.5}, r"braking\.limit_scale must be in \(0, 1\], got 1\.5"),
        ({"limit_scale": float("nan")}, r"braking\.limit_scale must be in \(0, 1\], got nan"),
        ({"damping": [1.0, -2.0, 0, 0, 0, 0, 0]}, r"braking\.damping: every gain .* ≥ 0"),
        ({"damping": [1.0, float("nan")] + [0.0] * 5}, r"braking\.damping: every gain"),
        ({"small_region_velocity": 0.0}, r"braking\.small_region_velocity must be > 0"),
        (
            {"damping": [1.0, 2.0]},
            r"braking\.damping: only joint_damping uses gains, and braking\.controller is "
            r"'simultaneous' \(remove braking\.damping or choose joint_damping\)",
        ),
        (
            {"controller": "hypercube", "damping": [1.0] * 7},
            r"braking\.damping: only joint_damping uses gains, .* is 'hypercube'",
        ),
    ],
)
def test_params_reject(fields, match):
    with pytest.raises(DrakeBrakeError, match=match):
        BrakingParams(**fields)


def test_params_revalidate_after_change():
    p = BrakingParams()
    p.limit_scale = 2.0
    with pytest.raises(DrakeBrakeError, match="limit_scale"):
        p.validate()
    with pytest.raises(DrakeBrakeError, match="limit_scale"):
        _law(p, TAU_MAX)


def test_law_rejects_damping_of_wrong_length():
    params = BrakingParams(controller="joint_damping", damping=[1.0, 2.0])
    with pytest.raises(DrakeBrakeError, match=r"braking\.damping: needs 7 gains .* got 2$"):
        _law(params, TAU_MAX)
    # The robot's default gains are checked too, and the message says they were the defaults.
    with pytest.raises(
        DrakeBrakeError,
        match=r"braking\.damping: needs 3 gains \(one per joint\), got 7 \(the robot's default",
    ):
        _law(BrakingParams(controller="joint_damping"), np.full(3, 50.0))


def test_joint_damping_gains_default_to_the_robots():
    params = BrakingParams(controller="joint_damping")
    assert params.damping == []
    np.testing.assert_array_equal(_law(params).damping, LWR_DAMPING)
    own = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    np.testing.assert_array_equal(
        _law(BrakingParams(controller="joint_damping", damping=own)).damping, own
    )
    with pytest.raises(
        DrakeBrakeError,
        match=r"braking\.damping: joint_damping needs 7 gains .* no default gains; set braking",
    ):
        make_law(params, effort_limit=TAU_MAX, control_period=DT)
    with pytest.raises(DrakeBrakeError, match=r"braking\.damping: every gain must be finite"):
        make_law(params, effort_limit=TAU_MAX, control_period=DT, default_damping=[-1.0] * 7)


@pytest.mark.parametrize("period", [0.0, -0.001, 0.5, float("nan"), float("inf"), "fast"])
def test_law_rejects_bad_control_period(period):
    match = r"control_period must be in \[0\.0001, 0\.1\] s, got"
    with pytest.raises(DrakeBrakeError, match=match):
        _law(BrakingParams(), control_period=period)


def test_law_keeps_its_control_period():
    law = _law(BrakingParams(), control_period=0.004)
    assert law.control_period == 0.004
    assert not hasattr(law.params, "control_period")


def test_registry_holds_the_three_laws():
    assert law_names() == ("joint_damping", "hypercube", "simultaneous")
    assert LAWS == {
        "joint_damping": JointDamping,
        "hypercube": Hypercube,
        "simultaneous": Simultaneous,
    }
    assert JointDamping.propagation is Propagation.DAMPING
    assert Hypercube.propagation is Simultaneous.propagation is Propagation.MODAL_BANG_BANG
    for name, cls in LAWS.items():
        law = _law(BrakingParams(controller=name))
        assert type(law) is cls and law.name == name


def test_register_law_refuses_a_second_class_for_a_name_and_non_laws():
    class Impostor(Simultaneous):
        pass

    with pytest.raises(
        DrakeBrakeError, match="register_law: 'simultaneous' is already Simultaneous, not Impostor"
    ):
        register_law(Impostor)
    assert LAWS["simultaneous"] is Simultaneous

    class Nameless(Simultaneous):
        name = ""

    with pytest.raises(DrakeBrakeError, match="register_law: Nameless has no name"):
        register_law(Nameless)
    with pytest.raises(DrakeBrakeError, match="is not a BrakingLaw subclass"):
        register_law(dict)
    assert law_names() == ("joint_damping", "hypercube", "simultaneous")


@pytest.mark.parametrize("controller", ["hypercube", "simultaneous"])
def test_modal_laws_need_no_damping_gains_for_another_arm(controller):
    """The LWR's default damping gains must not stop a 3-joint arm from using the modal laws."""
    law = _law(BrakingParams(controller=controller), np.array([50.0, 30.0, 10.0]))
    tau = law(np.diag([1.0, 0.5, 0.1]), np.zeros(3), np.zeros(3), np.array([1.0, -1.0, 0.5]))
    assert tau.shape == (3,) and np.all(np.abs(tau) <= law.tau_limit)
    assert np.all(tau * np.array([1.0, -1.0, 0.5]) < 0)  # every joint brakes


@pytest.mark.parametrize("v", [np.zeros(6), np.full(7, np.nan), np.zeros((7, 1))])
def test_law_rejects_bad_velocity(v):
    law = _law(BrakingParams(), TAU_MAX)
    with pytest.raises(DrakeBrakeError, match="braking: velocity must be 7 finite numbers"):
        law(np.eye(7), np.zeros(7), np.zeros(7), v)


# --- BrakingLaw ---------------------------------------------------------------------------

ALL_LAWS = [(c, s) for c in ("joint_damping", "hypercube", "simultaneous") for s in SMOOTHINGS]


@pytest.mark.parametrize(("controller", "smoothing"), ALL_LAWS)
def test_law_is_compensated_torque_plus_bias(controller, smoothing):
    params = BrakingParams(controller=controller, smoothing=smoothing)
    law = _law(params, TAU_MAX)
    rng = np.random.default_rng(8)
    for _ in range(10):
        M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
        v = rng.uniform(-V_MAX, V_MAX)
        Cv, g = rng.uniform(-0.2, 0.2, 7) * TAU_MAX, rng.uniform(-0.2, 0.2, 7) * TAU_MAX
        u_min, u_max = law.box(Cv, g)
        u = law.compensated(M, v, u_min, u_max)
        assert np.all((u >= u_min) & (u <= u_max))
        # What is sent is ũ + C q̇ + g exactly: the predictors integrate `compensated`.
        tau = law(M, Cv, g, v)
        np.testing.assert_allclose(tau, u + Cv + g, rtol=1e-12, atol=1e-12)
        assert np.all(np.abs(tau) <= law.tau_limit)
        np.testing.assert_array_equal(
            law.compensated(M, v, u_min, u_max, decomposition=decouple(M)), u
        )


@pytest.mark.parametrize(("controller", "smoothing"), ALL_LAWS)
def test_law_at_rest_holds_gravity(controller, smoothing):
    law = _law(BrakingParams(controller=controller, smoothing=smoothing), TAU_MAX)
    rng = np.random.default_rng(9)
    M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
    g = rng.uniform(-0.3, 0.3, 7) * TAU_MAX
    np.testing.assert_allclose(law(M, np.zeros(7), g, np.zeros(7)), g, atol=1e-12)


@pytest.mark.parametrize(("controller", "smoothing"), ALL_LAWS)
def test_where_the_scaled_limit_holds_gravity_the_law_is_the_thesis_one(controller, smoothing):
    """|g_i| + gravity_margin_i < limit_scale·τ_max,i on every joint: the box, the torque and
    its clip are torque_box's with the scaled limit, bit for bit."""
    params = BrakingParams(controller=controller, smoothing=smoothing)
    margin = 0.1 * TAU_MAX
    law = _law_with_margin(params, margin)
    rng = np.random.default_rng(31)
    for _ in range(10):
        M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
        v = rng.uniform(-V_MAX, V_MAX)
        Cv, g = rng.uniform(-0.3, 0.3, 7) * TAU_MAX, rng.uniform(-0.39, 0.39, 7) * TAU_MAX
        box = torque_box(TAU_MAX, Cv, g, 0.5)
        for a, b in zip(law.box(Cv, g), box, strict=True):
            np.testing.assert_array_equal(a, b)
        tau = law.compensated(M, v, *box) + Cv + g
        np.testing.assert_array_equal(law(M, Cv, g, v), np.clip(tau, -law.tau_limit, law.tau_limit))


def test_a_joint_whose_weight_the_scaled_limit_cannot_hold_takes_tau_max():
    """The switch per joint at |g_i| + gravity_margin_i ≥ limit_scale·τ_max,i: that joint's
    limit is τ_max,i (the box then holds zero, and the arm at rest is held), the others keep
    the scaled one; NaN keeps the scaled one."""
    margin = np.array([0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    law = _law_with_margin(BrakingParams(limit_scale=0.5), margin)
    L = 0.5 * TAU_MAX
    g = np.zeros(7)
    g[1] = L[1] - 10.0 - 1e-9  # just below: scaled
    np.testing.assert_array_equal(law.torque_limit(g), L)
    g[1] = L[1] - 10.0  # the margin reaches the limit: τ_max on joint 2 only
    np.testing.assert_array_equal(law.torque_limit(g), np.where(np.arange(7) == 1, TAU_MAX, L))
    g[3] = -L[3]  # joint 4 carries its whole scaled limit (no margin): τ_max there too
    np.testing.assert_array_equal(
        law.torque_limit(g), np.where(np.isin(np.arange(7), [1, 3]), TAU_MAX, L)
    )
    np.testing.assert_array_equal(law.torque_limit(np.full(7, np.nan)), L)
    g = 0.8 * TAU_MAX * np.array([0, 1, 0, -1, 0, 0, 0])  # beyond the scaled limit, within τ_max
    u_min, u_max = law.box(np.zeros(7), g)
    assert np.all(u_min < 0.0) and np.all(u_max > 0.0)  # (3.10) holds: the arm can be held
    np.testing.assert_allclose(law(np.eye(7), np.zeros(7), g, np.zeros(7)), g, atol=1e-12)
    rng = np.random.default_rng(32)
    v = rng.uniform(-V_MAX, V_MAX)
    assert np.all(np.abs(law(np.eye(7), np.zeros(7), g, v)) <= law.torque_limit(g))


def test_gravity_margin_is_checked():
    for bad in ([1.0] * 6, [-1.0] + [0.0] * 6, [np.nan] * 7):
        with pytest.raises(DrakeBrakeError, match="gravity_margin must be 7 finite numbers ≥ 0"):
            _law_with_margin(BrakingParams(), bad)


def _law_with_margin(params: BrakingParams, margin) -> BrakingLaw:
    return make_law(
        params,
        effort_limit=TAU_MAX,
        control_period=DT,
        default_damping=LWR_DAMPING,
        gravity_margin=margin,
    )


def test_law_tau_limit_and_plain_joint_damping():
    law = _law(BrakingParams(limit_scale=0.25), TAU_MAX)
    np.testing.assert_array_equal(law.tau_limit, 0.25 * TAU_MAX)
    rng = np.random.default_rng(10)
    M, v = _spd(rng, rng.uniform(0.1, 2.0, 7)), rng.uniform(-V_MAX, V_MAX)
    box = (-0.5 * TAU_MAX, 0.5 * TAU_MAX)
    params = BrakingParams(controller="joint_damping", smoothing="none")
    u = _law(params, TAU_MAX).compensated(M, v, *box)
    np.testing.assert_array_equal(u, np.clip(-np.asarray(LWR_DAMPING) * v, *box))


@pytest.mark.parametrize("smoothing", ["none", "small_region", "oscillation_check"])
@pytest.mark.parametrize("controller", ["hypercube", "simultaneous"])
def test_bang_bang_laws_stay_in_the_box_unclipped(controller, smoothing):
    """The pure laws keep ũ in the box by themselves: BrakingLaw's clips only catch rounding."""
    rng = np.random.default_rng(14)
    for _ in range(50):
        M = _spd(rng, np.geomspace(7e-5, 2.0, 7))
        m_Q, Q = decouple(M)
        v = rng.uniform(-V_MAX, V_MAX) * rng.choice([1.0, 1e-2, 1e-4])  # near rest too
        u_min, u_max = _box(rng)
        if controller == "hypercube":
            m_Q, Q = align_modes(m_Q, Q)
            u = hypercube_braking(m_Q, Q, v, u_min, u_max)
        else:
            u = simultaneous_braking(M, v, u_min, u_max)
        if smoothing == "small_region":
            u = small_region(u, v, 0.2)
        elif smoothing == "oscillation_check":
            u = oscillation_check(u, m_Q, Q, v, DT)
        slack = 1e-9 * TAU_MAX
        assert np.all((u >= u_min - slack) & (u <= u_max + slack))


# --- Constant inertia: simultaneous braking stops every mode at once (§3.3.2) ---------------


def _zoh_brake(law: BrakingLaw, M, v0, u_min, u_max, ticks: int) -> np.ndarray:
    """M q̈ = ũ with ũ held over each period: the exact update v += dt M⁻¹ ũ. Returns v_k."""
    dt = law.control_period
    decomposition = decouple(M)
    vs = [v0]
    for _ in range(ticks):
        u = law.compensated(M, vs[-1], u_min, u_max, decomposition=decomposition)
        vs.append(vs[-1] + dt * np.linalg.solve(M, u))
    return np.array(vs)


def _first_rest_tick(v_modal: np.ndarray, tol: np.ndarray) -> np.ndarray:
    """Per modal coordinate, the first tick from which it stays within tol of zero."""
    at_rest = np.abs(v_modal) <= tol
    # Stays at rest: every later tick at rest too.
    stays = np.flip(np.logical_and.accumulate(np.flip(at_rest, axis=0), axis=0), axis=0)
    assert np.all(stays[-1]), "a mode never came to rest"
    return stays.argmax(axis=0)


MASS_SPECTRA = {
    "well_conditioned": np.array([0.6, 0.8, 1.0, 1.2, 1.5, 1.7, 2.0]),
    "lwr_like": np.array([7e-5, 3.4e-3, 7.8e-3, 0.11, 0.36, 1.1, 2.0]),
}


@pytest.mark.parametrize("spectrum", sorted(MASS_SPECTRA))
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_simultaneous_stops_all_modes_at_once(spectrum, seed):
    rng = np.random.default_rng(seed)
    M = _spd(rng, MASS_SPECTRA[spectrum])
    u_min, u_max = _box(rng)
    v0 = rng.choice([-1.0, 1.0], 7) * V_MAX
    law = _law(BrakingParams(controller="simultaneous"), TAU_MAX)
    dt = law.control_period
    # Analytic stop time: joint j cancels its momentum (M q̇₀)_j at its bound at best, and the
    # simultaneous law holds ũ = −r₀ M q̇₀ constant, so T = 1/r₀ = max_j |(M q̇₀)_j| / |bound_j|.
    p0 = M @ v0
    T = np.max(np.where(p0 > 0, p0 / -u_min, -p0 / u_max))
    ticks = int(np.ceil(T / dt)) + 20
    vs = _zoh_brake(law, M, v0, u_min, u_max, ticks)
    _, Q = decouple(M)
    v_modal = vs @ Q
    tol = 1e-9 * np.abs(v_modal[0])
    assert np.all(np.abs(v_modal[0]) > 1e-3)  # every mode starts moving
    stop = _first_rest_tick(v_modal, tol)
    assert np.all(stop == stop[0]), stop
    assert abs(stop[0] * dt - T) <= dt
    # Before the stop every mode decelerates in proportion: q̇_k = (1 − k·dt/T) q̇₀.
    k = np.arange(stop[0])[:, None]
    np.testing.assert_allclose(vs[: stop[0]], (1 - k * dt / T) * v0, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("spectrum", sorted(MASS_SPECTRA))
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_hypercube_modes_stop_one_by_one(spectrum, seed):
    rng = np.random.default_rng(seed)
    M = _spd(rng, MASS_SPECTRA[spectrum])
    u_min, u_max = _box(rng)
    v0 = rng.choice([-1.0, 1.0], 7) * V_MAX
    law = _law(BrakingParams(controller="hypercube"), TAU_MAX)
    dt = law.control_period
    # Algorithm 1: mode i (aligned) brakes alone at k·bound_i, so it stops at m_i |q̇_Q,i| / k|b_i|.
    m_Q, Q = align_modes(*decouple(M))
    k = hypercube_scale(Q, u_min, u_max)
    v_Q0 = Q.T @ v0
    T = m_Q * np.abs(v_Q0) / (k * np.where(v_Q0 > 0, -u_min, u_max))
    vs = _zoh_brake(law, M, v0, u_min, u_max, int(np.ceil(T.max() / dt)) + 20)
    stop = _first_rest_tick(vs @ Q, 1e-9 * np.abs(v_Q0))
    np.testing.assert_array_less(np.abs(stop * dt - T), dt + 1e-12)
    # Unlike simultaneous braking, the modes do not stop together.
    assert stop.max() - stop.min() >= 5, stop
