"""Sliding surface (eqs. 5–6), eq. 15's law, hitting control (eq. 26), blend (eqs. 31–33)."""

from __future__ import annotations

import numpy as np

from afsmc.decoupling import decoupled_control
from afsmc.plant import NOMINAL, drift_and_gain
from afsmc.signals.reference import PAPER_REFERENCE
from afsmc.sliding import (
    blend_nonzero,
    hitting_control,
    inverse2,
    sliding_law,
    sliding_variable,
    switching,
)
from study.sim.simulator import _rk4


def test_sliding_variable_of_eq_5_with_and_without_integral():
    e, ed, ei = np.array([0.1, -0.2]), np.array([0.3, 0.05]), np.array([0.01, 0.02])
    s, rho = sliding_variable(e, ed, ei, np.array([2.0, 2.0]), np.array([0.0, 0.0]))
    np.testing.assert_allclose(s, ed + 2 * e)
    np.testing.assert_allclose(rho, 2 * ed)
    s, rho = sliding_variable(e, ed, ei, np.array([2.0, 2.0]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(s, ed + 2 * e + ei)
    np.testing.assert_allclose(rho, 2 * ed + e)


def test_hitting_control_of_eq_26():
    s = np.array([0.3, -0.1])
    u_eq = np.array([2.0, -1.0])
    ydd = np.array([0.5, -0.25])
    rho = np.array([-0.2, 0.4])
    g_max = np.full((2, 2), 1.9)
    u_h = hitting_control(s, np.array([16.0, 16.0]), g_max, u_eq, ydd, rho)
    expected_1 = 16 + 1.9 * (2 + 1) + 0.5 + 0.2
    expected_2 = -(16 + 1.9 * (2 + 1) + 0.25 + 0.4)
    np.testing.assert_allclose(u_h, [expected_1, expected_2])
    assert hitting_control(np.zeros(2), np.ones(2), g_max, u_eq, ydd, rho).tolist() == [0, 0]


def test_blend_memberships_sum_to_one_and_have_the_right_limits():
    s = np.array([0.0, 0.05, 1.0, -1.0])
    mu_nz = blend_nonzero(s, 0.05)
    mu_zo = np.exp(-((s / 0.05) ** 2))
    np.testing.assert_allclose(mu_nz + mu_zo, 1.0)
    assert mu_nz[0] == 0.0
    assert mu_nz[2] > 0.999
    assert mu_nz[3] > 0.999
    np.testing.assert_array_equal(blend_nonzero(s, 0.0), [0, 1, 1, 1])


def test_switching_is_sgn_of_eq_11_or_a_saturation():
    s = np.array([-2.0, 0.0, 0.01, 3.0])
    np.testing.assert_array_equal(switching(s, np.zeros(4)), [-1, 0, 1, 1])
    np.testing.assert_allclose(switching(s, np.full(4, 0.1)), [-1, 0, 0.1, 1])


def test_decoupling_network_of_eqs_12_to_14_equals_eq_15():
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(0.05, 0.6, 2) * rng.choice([-1, 1], 2)  # Ĉ invertible away from q = 0
        x = np.array([q[0], q[1], 0.0, 0.0])
        _, G = drift_and_gain(x, NOMINAL.as_array())
        v = rng.normal(size=2)
        G_inv, _ = inverse2(G)
        np.testing.assert_allclose(decoupled_control(G, v), G_inv @ v, rtol=1e-9)


def test_eq_15_with_the_exact_model_gives_sdot_equal_minus_K_sgn_s():
    """With exact f, G and no disturbance, ṡ = −K sgn s: |s| falls at rate K, then stays."""
    p = NOMINAL.as_array()
    K, alpha, Ts = 1.0, np.array([2.0, 2.0]), 1e-3
    x = np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # angles, rates, carriage
    d_p = np.zeros(8)
    s_hist = []
    for k in range(2500):
        r = PAPER_REFERENCE(k * Ts)
        s, rho = sliding_variable(r[:2] - x[:2], r[2:4] - x[2:4], np.zeros(2), alpha, np.zeros(2))
        f, G = drift_and_gain(x, p)
        G_inv, _ = inverse2(G)
        u = sliding_law(f, G_inv, r[4:6], rho, K * np.sign(s))
        s_hist.append(s)
        _rk4(x, u, k * Ts, Ts, p, 0, 0, d_p)
    s_hist = np.array(s_hist)
    s0 = np.abs(s_hist[0])
    band = 2 * K * Ts  # one sample of ṡ = −K sgn s, with margin for the switching overshoot
    for i in range(2):
        reach = int(np.ceil(s0[i] / K / Ts)) + 1
        assert np.all(np.abs(s_hist[reach:, i]) <= band), (i, np.abs(s_hist[reach:, i]).max())
        # before the band: ṡ = −K sgn s within rounding of the sampled loop
        sdot = np.diff(s_hist[: reach - 2, i]) / Ts
        np.testing.assert_allclose(sdot, -K * np.sign(s_hist[0, i]), atol=0.02 * K)
