"""The plant of paper §6 (docs/model/plant.md) against a symbolic Lagrangian derivation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from afsmc.plant import (
    NOMINAL,
    PendulumParameters,
    acceleration,
    coriolis,
    drift_and_gain,
    energy,
    gravity,
    input_matrix,
    mass_matrix,
)
from study.sim.simulator import _rk4


def _lagrangian_model():
    """Reduce the full carriage + pendulum Lagrangian symbolically (done here, in the test)."""
    xc, yc, q1, q2 = sp.symbols("xc yc q1 q2")
    vxc, vyc, v1, v2 = sp.symbols("vxc vyc v1 v2")
    m0, m1, l, g = sp.symbols("m0 m1 l g", positive=True)
    Q = sp.Matrix([xc, yc, q1, q2])
    V_ = sp.Matrix([vxc, vyc, v1, v2])
    # centre of mass of the pendulum relative to the pivot (docs/model/plant.md)
    com = sp.Matrix(
        [
            xc + l * sp.sin(q1) * sp.cos(q2),
            yc + l * sp.cos(q1) * sp.sin(q2),
            l * sp.cos(q1) * sp.cos(q2),
        ]
    )
    vel = com.jacobian(Q) * V_
    T = m0 * (vxc**2 + vyc**2) / 2 + m1 * (vel.T * vel)[0] / 2 + m1 * l**2 / 3 * (v1**2 + v2**2) / 2
    Vpot = m1 * g * l * sp.cos(q1) * sp.cos(q2)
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
    return _lagrangian_model()


def _reduced(lagrangian, x, p, carriage_velocity=(0.7, -1.3)):
    """Eliminate the carriage: H = Mqq − Mqc Mcc⁻¹ Mcq, N = −Mqc Mcc⁻¹, C + Z = bq − Mqc Mcc⁻¹ bc.

    The carriage velocity is arbitrary (non-zero on purpose): the reduced model must not depend
    on it (the Lagrangian is invariant under a uniform translation of the carriage).
    """
    M_f, b_f = lagrangian
    M = np.array(M_f(*x, *carriage_velocity, *p), dtype=float)
    b = np.array(b_f(*x, *carriage_velocity, *p), dtype=float).ravel()
    Mcc, Mcq, Mqc, Mqq = M[:2, :2], M[:2, 2:], M[2:, :2], M[2:, 2:]
    K = Mqc @ np.linalg.inv(Mcc)
    return Mqq - K @ Mcq, -K, b[2:] - K @ b[:2]


@pytest.mark.parametrize("params", [NOMINAL, PendulumParameters(2.0, 0.3, 0.8, 9.81)])
def test_numeric_model_equals_symbolic_lagrangian(lagrangian, params, random_states):
    p = params.as_array()
    for x in random_states(25, seed=1):
        H_ref, N_ref, bias_ref = _reduced(lagrangian, x, p)
        _, _, gravity_ref = _reduced(lagrangian, np.array([x[0], x[1], 0.0, 0.0]), p)
        q, qd = x[:2].copy(), x[2:].copy()
        np.testing.assert_allclose(mass_matrix(q, p), H_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(input_matrix(q, p), N_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(gravity(q, p), gravity_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(
            coriolis(q, qd, p), bias_ref - gravity_ref, rtol=1e-12, atol=1e-12
        )


def test_H_and_Z_equal_the_papers_printed_formulas(random_states):
    m0, m1, l, g = NOMINAL.as_array()
    k = m1**2 * l**2 / (m0 + m1)
    for x in random_states(20, seed=2):
        c1, s1, c2, s2 = math.cos(x[0]), math.sin(x[0]), math.cos(x[1]), math.sin(x[1])
        # paper §6, as printed
        H11 = m1 * l**2 * (1 / 3 + c2**2 + s1**2 * s2**2) - k * (c1**2 * c2**2 + s1**2 * s2**2)
        H12 = (2 * m1**2 * l**2 / (m0 + m1) - m1 * l**2) * c1 * s1 * c2 * s2
        H22 = m1 * l**2 * (1 / 3 + s2**2 + c1**2 * c2**2) - k * (s1**2 * s2**2 + c1**2 * c2**2)
        Z = -m1 * g * l * np.array([s1 * c2, c1 * s2])
        H = mass_matrix(x[:2].copy(), NOMINAL.as_array())
        np.testing.assert_allclose(H, [[H11, H12], [H12, H22]], rtol=1e-13)
        np.testing.assert_allclose(gravity(x[:2].copy(), NOMINAL.as_array()), Z, rtol=1e-13)


def test_printed_N_with_l_squared_and_plus_sign_disagrees_with_the_lagrangian(lagrangian):
    """The paper's N (m1 l²/(m0+m1), +) is a typo; the derivation says m1 l, −.

    See docs/model/deviations.md.
    """
    p = NOMINAL.as_array()
    x = np.array([0.1, -0.2, 0.0, 0.0])
    _, N_ref, _ = _reduced(lagrangian, x, p)
    m0, m1, l, _ = p
    c1, s1, c2, s2 = np.cos(x[0]), np.sin(x[0]), np.cos(x[1]), np.sin(x[1])
    printed = m1 * l**2 / (m0 + m1) * np.array([[c1 * c2, -s1 * s2], [-s1 * s2, c1 * c2]])
    assert not np.allclose(printed, N_ref)
    np.testing.assert_allclose(-printed / l, N_ref, rtol=1e-12)


def test_energy_is_conserved_without_input():
    p = NOMINAL.as_array()
    x = np.array([0.3, -0.2, 0.5, 0.3, 0.0, 0.0, 0.0, 0.0])  # with the carriage, at rest
    e0 = energy(x, p)
    u = np.zeros(2)
    d_p = np.zeros(8)
    worst = 0.0
    h = 1e-4
    for k in range(30_000):  # 3 s
        _rk4(x, u, k * h, h, p, 0, 0, d_p)
        worst = max(worst, abs(energy(x, p) - e0))
    assert worst < 1e-10 * abs(e0), worst


def test_H_is_symmetric_positive_definite_over_the_operating_region(random_states):
    for params in (NOMINAL, NOMINAL.scaled(m1=2.0), NOMINAL.scaled(m1=0.5, l=1.5)):
        p = params.as_array()
        for x in random_states(400, seed=3, q=1.2):
            H = mass_matrix(x[:2].copy(), p)
            assert H[0, 1] == H[1, 0]
            assert np.linalg.eigvalsh(H).min() > 0


def test_controller_form_of_eq_1(random_states):
    """q̈ = f + G u + H⁻¹ d (eq. 1), G(0) = −(4/3) I, and the bounds over the operating box."""
    p = NOMINAL.as_array()
    f0, G0 = drift_and_gain(np.zeros(4), p)
    np.testing.assert_allclose(G0, -4 / 3 * np.eye(2), rtol=1e-12)
    np.testing.assert_allclose(f0, 0, atol=1e-15)
    rng = np.random.default_rng(4)
    g_max = f_max = 0.0
    for x in random_states(3000, seed=5, q=0.6, qd=1.0):
        u, d = rng.normal(size=2), rng.normal(size=2)
        f, G = drift_and_gain(x, p)
        H = mass_matrix(x[:2].copy(), p)
        expected = f + G @ u + np.linalg.solve(H, d)
        np.testing.assert_allclose(acceleration(x, u, d, p), expected, rtol=1e-10, atol=1e-12)
        g_max, f_max = max(g_max, np.abs(G).max()), max(f_max, np.abs(f).max())
    assert 1.3 < g_max < 1.9  # measured 1.397; the paper's |g|max = 1.9 bounds it
    assert 8.0 < f_max < 16.0  # measured 10.82; the paper's |f|max = 16 bounds it


@pytest.mark.parametrize(
    ("field", "value"), [("m0", -1.0), ("m1", 0.0), ("l", float("nan")), ("g", "9.81")]
)
def test_bad_parameters_are_named(field, value):
    with pytest.raises((ValueError, TypeError), match=f"PendulumParameters.{field}"):
        PendulumParameters(**{field: value})


def test_bounds_of_f_and_G_over_the_operating_box():
    """An earlier note quoted max |g_ij| ≈ 1.40 and max |f_i| ≈ 10.5 over |q| ≤ 0.6, |q̇| ≤ 1.

    The grid says 1.397 and 10.82 (at the corner q = (−0.6, −0.6), q̇ = (−1, −1)): the note's
    10.5 is a little low; both stay inside the paper's |g|max = 1.9 and |f|max = 16.
    """
    p = NOMINAL.as_array()
    q = np.linspace(-0.6, 0.6, 13)
    qd = np.linspace(-1.0, 1.0, 5)
    f_max = g_max = 0.0
    for x in np.array(np.meshgrid(q, q, qd, qd)).reshape(4, -1).T:
        f, G = drift_and_gain(np.ascontiguousarray(x), p)
        f_max, g_max = max(f_max, np.abs(f).max()), max(g_max, np.abs(G).max())
    assert f_max == pytest.approx(10.82, abs=0.01)
    assert g_max == pytest.approx(1.397, abs=0.002)
