"""The two-link arm of Slotine & Li, Ex. 9.1–9.2 (afsmc/plants/arm_model.py), on its own.

Checked here without MuJoCo (tests/test_arm_mujoco.py is the outside check): the packed
parameters of Ex. 9.2; H symmetric positive definite; Ḣ − 2C skew-symmetric; the kinetic
energy conserved along a free motion; f, G against q̈; H and C derived afresh with sympy from
the Lagrangian of the two bodies; the regressor Y with H q̈r + C q̇r = Y a; and the parameter
validation. Derivation: docs/model/arm.md.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from afsmc.plants import arm_model
from afsmc.plants.arm_model import ARM_NOMINAL, ArmParameters

P = ARM_NOMINAL.as_array()
OTHER = ArmParameters(m1=1.7, l1=0.8, me=3.1, delta_e=-0.4, I1=0.2, lc1=0.35, Ie=0.4, lce=0.45)
ARMS = pytest.mark.parametrize("params", [ARM_NOMINAL, OTHER], ids=["nominal", "other"])
ENERGY_TOLERANCE = 1e-8
"""Relative drift of ½ q̇ᵀ H q̇ allowed along a 2 s free RK4 run at 1 ms (measured 4e-10
for the nominal arm, 1e-11 for the other; RK4's energy error, not the model's)."""


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5.0, 5.0, 2)


# ---------------------------------------------------------------------------- parameters


def test_the_packed_parameters_are_those_of_example_9_2():
    a = ARM_NOMINAL.as_array()
    np.testing.assert_allclose(a, [3.34, 0.97, 1.0392, 0.6], rtol=0, atol=5e-5)
    np.testing.assert_allclose(a, [3.34, 0.97, 0.6 * math.sqrt(3.0), 0.6], rtol=1e-14)
    unpacked = arm_model.ARM_LAYOUT.unpack(a)
    assert list(unpacked) == ["a1", "a2", "a3", "a4"]
    assert unpacked["a3"] == a[2]


def test_scaled_multiplies_one_parameter_and_leaves_the_others():
    heavy = ARM_NOMINAL.scaled(me=1.5)
    assert heavy.me == pytest.approx(3.0)
    assert heavy.Ie == ARM_NOMINAL.Ie
    assert heavy.lce == ARM_NOMINAL.lce
    a, b = ARM_NOMINAL.as_array(), heavy.as_array()
    # a2 = Ie + me lce² and a3, a4 ∝ me: only the me terms move
    assert b[1] - a[1] == pytest.approx(1.0 * 0.36)
    np.testing.assert_allclose(b[2:], 1.5 * a[2:], rtol=1e-14)


@pytest.mark.parametrize(
    ("field", "value", "shown"),
    [
        ("me", True, "True"),
        ("m1", False, "False"),
        ("Ie", float("nan"), "nan"),
        ("l1", float("inf"), "inf"),
        ("me", -2.0, "-2.0"),
        ("m1", 0.0, "0.0"),
        ("lce", -0.6, "-0.6"),
        ("I1", "0.12", "'0.12'"),
        ("delta_e", float("nan"), "nan"),
        ("delta_e", None, "None"),
    ],
)
def test_bad_parameters_are_rejected_naming_the_field_and_value(field, value, shown):
    with pytest.raises(ValueError, match=rf"^arm\.{field}: got ") as info:
        ArmParameters(**{field: value})
    assert f"got {shown}," in str(info.value), str(info.value)


def test_a_negative_payload_angle_is_a_valid_arm():
    assert ArmParameters(delta_e=-math.pi / 6).as_array()[3] == pytest.approx(-0.6)


def test_scaling_to_a_bad_value_is_rejected_too():
    with pytest.raises(ValueError, match=r"arm\.me: got -2\.0"):
        ARM_NOMINAL.scaled(me=-1.0)


# ------------------------------------------------------------------- structure of H and C


@ARMS
def test_the_mass_matrix_is_symmetric_positive_definite(params):
    p = params.as_array()
    for q, _ in _states(500, 1):
        H = arm_model.mass_matrix(q, p)
        assert H[0, 1] == H[1, 0]
        assert np.linalg.eigvalsh(H).min() > 0.0


def test_the_mass_matrix_is_positive_definite_for_random_physical_arms():
    rng = np.random.default_rng(12)
    for _ in range(300):
        params = ArmParameters(
            *rng.uniform(0.1, 3.0, 3), rng.uniform(-math.pi, math.pi), *rng.uniform(0.01, 2.0, 4)
        )
        p = params.as_array()
        for q, _ in _states(5, int(rng.integers(1 << 30))):
            assert np.linalg.eigvalsh(arm_model.mass_matrix(q, p)).min() > 0.0


def test_the_nominal_inertia_bounds_quoted_in_the_docs():
    """Over all q2, eig H ∈ [0.131, 6.58] and so eig G = eig H⁻¹ ∈ [0.152, 7.66]."""
    eig = np.array(
        [
            np.linalg.eigvalsh(arm_model.mass_matrix(np.array([0.0, q2]), P))
            for q2 in np.linspace(-math.pi, math.pi, 20001)
        ]
    )
    assert eig.min() == pytest.approx(0.1305, abs=1e-3)
    assert eig.max() == pytest.approx(6.579, abs=1e-3)
    assert 1.0 / eig.max() == pytest.approx(0.152, abs=1e-3)
    assert 1.0 / eig.min() == pytest.approx(7.66, abs=1e-2)


@ARMS
def test_hdot_minus_two_c_is_skew_symmetric(params):
    """Ḣ by a central difference along q̇ (Ḣ = Σ ∂H/∂q_k q̇_k): a step of ε = 1e-5 rad along
    the unit direction of q̇, error ~ε² |q̇| plus rounding ~1e-16 |q̇| / ε, both ≲ 1e-9; the
    worst asymmetry measured is 1.5e-10 of |q̇| √(a3² + a4²), required < 1e-8."""
    p = params.as_array()
    step = 1e-5
    for q, qd in _states(300, 2):
        speed = float(np.linalg.norm(qd))
        n = qd / speed
        H_plus, H_minus = (
            arm_model.mass_matrix(q + step * n, p),
            arm_model.mass_matrix(q - step * n, p),
        )
        H_dot = speed * (H_plus - H_minus) / (2 * step)
        C = arm_model.coriolis_matrix(q, qd, p)
        N = H_dot - 2.0 * C
        # N's entries are ±h(q2) q̇_k, of order |q̇| √(a3² + a4²) (but ~0 where h(q2) = 0)
        scale = speed * math.hypot(p[2], p[3])
        assert np.abs(N).max() > 0.0  # not trivially skew: N has entries
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-8 * scale)
        np.testing.assert_allclose(H_dot, C + C.T, rtol=0, atol=1e-8 * scale)  # the same fact
        # and so q̇ᵀ (Ḣ − 2C) q̇ = 0: the power identity behind the energy balance
        assert abs(qd @ N @ qd) < 1e-8 * scale * (qd @ qd)


def _free_rk4(x0: np.ndarray, p: np.ndarray, dt: float, steps: int) -> np.ndarray:
    zero = np.zeros(2)

    def rhs(x):
        return np.concatenate([x[2:4], arm_model.acceleration(x, zero, zero, p)])

    out = np.empty((steps + 1, 4))
    out[0] = x = x0.copy()
    for k in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * dt * k1)
        k3 = rhs(x + 0.5 * dt * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[k + 1] = x
    return out


@ARMS
def test_kinetic_energy_is_conserved_along_a_free_motion(params):
    """τ = d = 0 for 2 s at 1 ms from a fast start (the arm whirls through several turns)."""
    p = params.as_array()
    x0 = np.array([0.3, -1.1, 3.0, -4.0])
    path = _free_rk4(x0, p, 1e-3, 2000)
    energy = np.array([arm_model.kinetic_energy(x, p) for x in path])
    assert energy[0] == pytest.approx(0.5 * x0[2:] @ arm_model.mass_matrix(x0[:2], p) @ x0[2:])
    assert np.ptp(path[:, 1]) > 1.0  # the elbow moves: the Coriolis terms are exercised
    drift = np.abs(energy - energy[0]).max() / energy[0]
    assert drift < ENERGY_TOLERANCE, drift


# ----------------------------------------------------------------------- controller form


@ARMS
def test_drift_and_gain_reproduce_the_acceleration(params):
    """f + G (u + d) = q̈, with G = H⁻¹ (symmetric positive definite) and f = −H⁻¹ C q̇."""
    p = params.as_array()
    rng = np.random.default_rng(3)
    zero = np.zeros(2)
    for q, qd in _states(500, 3):
        x = np.array([*q, *qd])
        u, d = rng.uniform(-20.0, 20.0, 2), rng.uniform(-5.0, 5.0, 2)
        f, G = arm_model.drift_and_gain(x, p)
        H = arm_model.mass_matrix(q, p)
        C = arm_model.coriolis_matrix(q, qd, p)
        np.testing.assert_allclose(G, np.linalg.inv(H), rtol=1e-12, atol=1e-14)
        assert G[0, 1] == G[1, 0]
        assert np.linalg.eigvalsh(G).min() > 0.0
        np.testing.assert_allclose(f, -np.linalg.solve(H, C @ qd), rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(
            f + G @ u, arm_model.acceleration(x, u, zero, p), rtol=1e-12, atol=1e-12
        )
        np.testing.assert_allclose(
            f + G @ (u + d), arm_model.acceleration(x, u, d, p), rtol=1e-12, atol=1e-12
        )
        scalar = arm_model.drift_and_gain_scalar(*x, p)
        np.testing.assert_array_equal(scalar, [*f, *G.ravel()])


@ARMS
def test_acceleration_solves_the_equation_of_motion(params):
    p = params.as_array()
    rng = np.random.default_rng(4)
    for q, qd in _states(300, 4):
        tau = rng.uniform(-20.0, 20.0, 2)
        qdd = arm_model.acceleration(np.array([*q, *qd]), tau, np.zeros(2), p)
        lhs = arm_model.mass_matrix(q, p) @ qdd + arm_model.coriolis_matrix(q, qd, p) @ qd
        np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-11 * max(1.0, np.abs(tau).max()))


# ------------------------------------------------------------------ symbolic derivation


class _Lagrangian:
    """T of link 1 and of the link-2-plus-payload body, from their centres of mass."""

    def __init__(self) -> None:
        t = sp.Symbol("t", real=True)
        m1, l1, me, de, I1, lc1, Ie, lce = sp.symbols(
            "m1 l1 me delta_e I1 lc1 Ie lce", positive=True
        )
        self.physical = (m1, l1, me, de, I1, lc1, Ie, lce)
        q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
        # centres of mass in the plane; the payload lies δe clockwise of link 2's axis
        r1 = sp.Matrix([lc1 * sp.cos(q1), lc1 * sp.sin(q1)])
        re = sp.Matrix([l1 * sp.cos(q1), l1 * sp.sin(q1)]) + lce * sp.Matrix(
            [sp.cos(q1 + q2 - de), sp.sin(q1 + q2 - de)]
        )
        v1, ve = r1.diff(t), re.diff(t)
        w1, we = q1.diff(t), (q1 + q2).diff(t)  # angular velocities about z
        T = (
            sp.Rational(1, 2) * m1 * (v1.T * v1)[0]
            + sp.Rational(1, 2) * I1 * w1**2
            + sp.Rational(1, 2) * me * (ve.T * ve)[0]
            + sp.Rational(1, 2) * Ie * we**2
        )
        # generalised forces τ_i = d/dt ∂T/∂q̇_i − ∂T/∂q_i (V = 0: horizontal plane)
        tau = [sp.diff(T.diff(qi.diff(t)), t) - T.diff(qi) for qi in (q1, q2)]
        self.q = sp.symbols("q1 q2", real=True)
        self.qd = sp.symbols("qd1 qd2", real=True)
        self.qdd = sp.symbols("qdd1 qdd2", real=True)
        functions = (q1, q2)

        def flat(e):
            # q̈ first, then q̇, then q itself (so no derivative is left dangling)
            e = e.subs({f.diff(t, 2): s for f, s in zip(functions, self.qdd, strict=True)})
            e = e.subs({f.diff(t): s for f, s in zip(functions, self.qd, strict=True)})
            return e.subs({f: s for f, s in zip(functions, self.q, strict=True)})

        self.T = sp.expand(flat(T))
        self.tau = [sp.expand(flat(e)) for e in tau]
        self.H = sp.Matrix(2, 2, lambda i, j: sp.diff(self.T, self.qd[i], self.qd[j]))
        args = (*self.q, *self.qd, *self.qdd, *self.physical)
        self.tau_fn = sp.lambdify(args, self.tau, "numpy")
        self.H_fn = sp.lambdify((*self.q, *self.physical), self.H, "numpy")
        self.T_fn = sp.lambdify((*self.q, *self.qd, *self.physical), self.T, "numpy")


@pytest.fixture(scope="module")
def lagrangian() -> _Lagrangian:
    return _Lagrangian()


def _physical(params: ArmParameters) -> tuple[float, ...]:
    return (
        params.m1,
        params.l1,
        params.me,
        params.delta_e,
        params.I1,
        params.lc1,
        params.Ie,
        params.lce,
    )


def test_the_lagrangian_mass_matrix_is_the_a_form_symbolically(lagrangian):
    """∂²T/∂q̇∂q̇ equals H(a1..a4) identically, with a1..a4 as the code packs them."""
    m1, l1, me, de, I1, lc1, Ie, lce = lagrangian.physical
    a1 = I1 + m1 * lc1**2 + Ie + me * lce**2 + me * l1**2
    a2 = Ie + me * lce**2
    a3, a4 = me * l1 * lce * sp.cos(de), me * l1 * lce * sp.sin(de)
    c2, s2 = sp.cos(lagrangian.q[1]), sp.sin(lagrangian.q[1])
    H_a = sp.Matrix(
        [[a1 + 2 * a3 * c2 + 2 * a4 * s2, a2 + a3 * c2 + a4 * s2], [a2 + a3 * c2 + a4 * s2, a2]]
    )
    # expand the angle sums, then sin² = 1 − cos² for each angle: a polynomial identity in
    # the cosines and sines (trigsimp reaches the same zeros, 100 times slower)
    pythagoras = {sp.sin(x) ** 2: 1 - sp.cos(x) ** 2 for x in (*lagrangian.q, de)}
    difference = (lagrangian.H - H_a).applyfunc(
        lambda e: sp.expand(sp.expand(sp.expand_trig(e)).subs(pythagoras))
    )
    assert difference == sp.zeros(2, 2)


@ARMS
def test_the_euler_lagrange_equations_are_h_qdd_plus_c_qd(lagrangian, params):
    """At random (q, q̇, q̈): d/dt ∂T/∂q̇ − ∂T/∂q = H q̈ + C q̇ from the kernels; also H, T."""
    p = params.as_array()
    phys = _physical(params)
    rng = np.random.default_rng(8)
    for q, qd in _states(20, 8):
        qdd = rng.uniform(-10.0, 10.0, 2)
        tau = np.array(lagrangian.tau_fn(*q, *qd, *qdd, *phys), dtype=float)
        ours = arm_model.mass_matrix(q, p) @ qdd + arm_model.coriolis_matrix(q, qd, p) @ qd
        np.testing.assert_allclose(ours, tau, rtol=1e-12, atol=1e-11)
        H = np.array(lagrangian.H_fn(*q, *phys), dtype=float)
        np.testing.assert_allclose(arm_model.mass_matrix(q, p), H, rtol=1e-13, atol=1e-13)
        T = float(lagrangian.T_fn(*q, *qd, *phys))
        assert arm_model.kinetic_energy(np.array([*q, *qd]), p) == pytest.approx(T, rel=1e-13)


def test_the_payload_on_the_other_side_gives_a_different_arm(lagrangian):
    """With the payload at +δe the Lagrangian's H12 is a2 + a3 cos q2 − a4 sin q2 instead."""
    q, phys = np.array([0.0, 1.0]), list(_physical(ARM_NOMINAL))
    mirrored = phys.copy()
    mirrored[3] = -phys[3]
    H_mirror = np.array(lagrangian.H_fn(*q, *mirrored), dtype=float)
    _, a2, a3, a4 = P
    assert H_mirror[0, 1] == pytest.approx(a2 + a3 * math.cos(1.0) - a4 * math.sin(1.0))
    assert abs(H_mirror[0, 1] - arm_model.mass_matrix(q, P)[0, 1]) > 0.5


# ---------------------------------------------------------------------------- regressor


def _regressor(q, qd, qrd, qrdd) -> np.ndarray:
    """Y(q, q̇, q̇r, q̈r) of Slotine & Li, with H q̈r + C q̇r = Y a (docs/model/arm.md)."""
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    w = qd[1] * qrd[0] + (qd[0] + qd[1]) * qrd[1]
    return np.array(
        [
            [
                qrdd[0],
                qrdd[1],
                c2 * (2 * qrdd[0] + qrdd[1]) - s2 * w,
                s2 * (2 * qrdd[0] + qrdd[1]) + c2 * w,
            ],
            [
                0.0,
                qrdd[0] + qrdd[1],
                c2 * qrdd[0] + s2 * qd[0] * qrd[0],
                s2 * qrdd[0] - c2 * qd[0] * qrd[0],
            ],
        ]
    )


def test_the_regressor_is_linear_in_a_symbolically():
    """H q̈r + C q̇r − Y a ≡ 0 with H, C in the a-form and Y as written out."""
    # Y does not depend on q1 (nor do H and C): the arm's dynamics are invariant to rotation
    q2, qd1, qd2, r1, r2, rr1, rr2 = sp.symbols("q2 qd1 qd2 r1 r2 rr1 rr2", real=True)
    a = sp.Matrix(sp.symbols("a1:5", real=True))
    c2, s2 = sp.cos(q2), sp.sin(q2)
    h = a[2] * s2 - a[3] * c2
    H = sp.Matrix(
        [
            [a[0] + 2 * a[2] * c2 + 2 * a[3] * s2, a[1] + a[2] * c2 + a[3] * s2],
            [a[1] + a[2] * c2 + a[3] * s2, a[1]],
        ]
    )
    C = sp.Matrix([[-h * qd2, -h * (qd1 + qd2)], [h * qd1, 0]])
    w = qd2 * r1 + (qd1 + qd2) * r2
    Y = sp.Matrix(
        [
            [rr1, rr2, c2 * (2 * rr1 + rr2) - s2 * w, s2 * (2 * rr1 + rr2) + c2 * w],
            [0, rr1 + rr2, c2 * rr1 + s2 * qd1 * r1, s2 * rr1 - c2 * qd1 * r1],
        ]
    )
    residual = (H * sp.Matrix([rr1, rr2]) + C * sp.Matrix([r1, r2]) - Y * a).applyfunc(sp.expand)
    assert residual == sp.zeros(2, 1)


@ARMS
def test_the_regressor_matches_the_kernels(params):
    p = params.as_array()
    rng = np.random.default_rng(6)
    for q, qd in _states(300, 6):
        qrd, qrdd = rng.uniform(-5.0, 5.0, 2), rng.uniform(-10.0, 10.0, 2)
        lhs = arm_model.mass_matrix(q, p) @ qrdd + arm_model.coriolis_matrix(q, qd, p) @ qrd
        np.testing.assert_allclose(_regressor(q, qd, qrd, qrdd) @ p, lhs, rtol=1e-12, atol=1e-11)


def test_inverse_dynamics_inverts_the_forward_model() -> None:
    """τ = H v + C q̇ (the computed-torque law's model) gives back q̈ = v through the dynamics."""
    from afsmc.plants.arm_model import ARM_NOMINAL, acceleration_scalar, inverse_dynamics_scalar

    p = ARM_NOMINAL.as_array()
    rng = np.random.default_rng(7)
    for q1, q2, qd1, qd2, v1, v2 in rng.uniform(-3.0, 3.0, size=(200, 6)):
        tau1, tau2 = inverse_dynamics_scalar(q2, qd1, qd2, v1, v2, p)
        a1, a2 = acceleration_scalar(q1, q2, qd1, qd2, tau1, tau2, 0.0, 0.0, p)
        assert abs(a1 - v1) < 1e-10 * (1 + abs(v1))
        assert abs(a2 - v2) < 1e-10 * (1 + abs(v2))
