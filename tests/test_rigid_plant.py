"""The rigid-rod plant (afsmc/rigid_plant.py) against a symbolic Lagrangian derivation."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from afsmc import plant as paper
from afsmc import rigid_plant as rigid
from afsmc.plant import NOMINAL, PendulumParameters


def _rigid_lagrangian():
    """Full carriage + uniform thin rod Lagrangian, reduced by elimination (done here)."""
    xc, yc, q1, q2 = sp.symbols("xc yc q1 q2")
    vxc, vyc, v1, v2 = sp.symbols("vxc vyc v1 v2")
    m0, m1, l, g = sp.symbols("m0 m1 l g", positive=True)
    Q = sp.Matrix([xc, yc, q1, q2])
    V_ = sp.Matrix([vxc, vyc, v1, v2])
    t1, t2 = sp.tan(q1), sp.tan(q2)
    n = sp.Matrix([t1, t2, 1]) / sp.sqrt(1 + t1**2 + t2**2)  # tan q1 = n_x/n_z, tan q2 = n_y/n_z
    com = sp.Matrix([xc, yc, 0]) + l * n
    vel = com.jacobian(Q) * V_
    ndot = n.jacobian(Q) * V_
    T = (
        m0 * (vxc**2 + vyc**2) / 2
        + m1 * (vel.T * vel)[0] / 2
        + m1 * l**2 / 3 * (ndot.T * ndot)[0] / 2
    )  # inertia m1 l²/3 about transverse axes
    Vpot = m1 * g * l * n[2]
    dT_dv = sp.Matrix([sp.diff(T, v) for v in V_])
    M = dT_dv.jacobian(V_)
    bias = (
        dT_dv.jacobian(Q) * V_
        - sp.Matrix([sp.diff(T, q) for q in Q])
        + sp.Matrix([sp.diff(Vpot, q) for q in Q])
    )
    args = (q1, q2, v1, v2, vxc, vyc, m0, m1, l, g)
    return sp.lambdify(args, M, "numpy"), sp.lambdify(args, bias, "numpy")


@pytest.fixture(scope="module")
def lagrangian():
    return _rigid_lagrangian()


def _full(lagrangian, x, p, carriage_velocity=(0.7, -1.3)):
    M_f, b_f = lagrangian
    M = np.array(M_f(*x, *carriage_velocity, *p), dtype=float)
    b = np.array(b_f(*x, *carriage_velocity, *p), dtype=float).ravel()
    return M, b


def _reduced(lagrangian, x, p):
    """H = Mqq − Mqc Mcc⁻¹ Mcq, N = −Mqc Mcc⁻¹, C + Z = bq − Mqc Mcc⁻¹ bc."""
    M, b = _full(lagrangian, x, p)
    Mcc, Mcq, Mqc, Mqq = M[:2, :2], M[:2, 2:], M[2:, :2], M[2:, 2:]
    K = Mqc @ np.linalg.inv(Mcc)
    return Mqq - K @ Mcq, -K, b[2:] - K @ b[:2]


@pytest.mark.parametrize("params", [NOMINAL, PendulumParameters(2.0, 0.3, 0.8, 9.81)])
def test_rigid_model_equals_symbolic_lagrangian(lagrangian, params, random_states):
    p = params.as_array()
    for x in random_states(25, seed=3):
        H_ref, N_ref, bias_ref = _reduced(lagrangian, x, p)
        _, _, gravity_ref = _reduced(lagrangian, np.array([x[0], x[1], 0.0, 0.0]), p)
        q, qd = x[:2].copy(), x[2:].copy()
        np.testing.assert_allclose(rigid.mass_matrix(q, p), H_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rigid.input_matrix(q, p), N_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rigid.gravity(q, p), gravity_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(
            rigid.coriolis(q, qd, p) + rigid.gravity(q, p), bias_ref, rtol=1e-11, atol=1e-12
        )


def test_carriage_acceleration_solves_the_full_equations(lagrangian, random_states):
    """(q̈, ẍc, ÿc) from the kernels solve M_full a + b_full = (u, d) of the full Lagrangian."""
    p = PendulumParameters(1.3, 0.7, 0.6, 9.81).as_array()
    rng = np.random.default_rng(5)
    for x in random_states(20, seed=9):
        u, d = rng.normal(size=2) * 5, rng.normal(size=2)
        M, b = _full(lagrangian, x, p)
        qdd = rigid.acceleration(np.ascontiguousarray(x), u, d, p)
        ac = rigid.carriage_acceleration_scalar(*x, *qdd, *u, p)
        a = np.array([*ac, *qdd])
        np.testing.assert_allclose(M @ a + b, np.concatenate([u, d]), rtol=1e-10, atol=1e-10)


def test_rigid_equals_paper_at_upright_and_differs_when_tilted():
    p = NOMINAL.as_array()
    zero = np.zeros(2)
    np.testing.assert_allclose(rigid.mass_matrix(zero, p), paper.mass_matrix(zero, p), rtol=1e-15)
    np.testing.assert_allclose(rigid.input_matrix(zero, p), paper.input_matrix(zero, p), rtol=1e-15)
    _, G = rigid.drift_and_gain(np.zeros(4), p)
    np.testing.assert_allclose(G, -4.0 / 3.0 * np.eye(2), rtol=1e-14)
    x = np.array([0.6, 0.6, 0.0, 0.0])
    _, G_rigid = rigid.drift_and_gain(x, p)
    _, G_paper = paper.drift_and_gain(x, p)
    # the paper's off-diagonal is several times the rigid rod's at q = (0.6, 0.6)
    assert abs(G_paper[0, 1]) > 3 * abs(G_rigid[0, 1])


def test_centre_of_mass_is_at_distance_l(random_states):
    p = NOMINAL.as_array()
    for q1, q2, *_ in random_states(20, seed=3):
        X, Y, Z = rigid.centre_of_mass_scalar(q1, q2, p)
        assert np.hypot(np.hypot(X, Y), Z) == pytest.approx(NOMINAL.l, rel=1e-14)
        assert pytest.approx(np.tan(q1), rel=1e-12) == X / Z
        assert pytest.approx(np.tan(q2), rel=1e-12) == Y / Z


def test_energy_is_conserved_without_input():
    """RK4 at dt = 1e-4 over 0.6 s holds the free rod's reduced energy as it falls to |q1| ≈ 1."""
    p = NOMINAL.as_array()
    x = np.array([0.1, -0.05, 0.2, 0.1])
    e0 = rigid.energy(x, p)
    h = 1e-4
    for _ in range(6_000):  # 0.6 s: the chart tan q is singular at the horizontal
        k1 = _rate(x, p)
        k2 = _rate(x + 0.5 * h * k1, p)
        k3 = _rate(x + 0.5 * h * k2, p)
        k4 = _rate(x + h * k3, p)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert abs(x[0]) > 0.5 or abs(x[1]) > 0.5  # it fell a long way
    assert abs(rigid.energy(x, p) - e0) < 1e-10 * abs(e0)


def _rate(x, p):
    qdd = rigid.acceleration(np.ascontiguousarray(x), np.zeros(2), np.zeros(2), p)
    return np.array([x[2], x[3], qdd[0], qdd[1]])
