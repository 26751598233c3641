"""The AFSMC (paper §§3–5): control law, adaptive laws (eqs. 24–25), Lyapunov function (eq. 27)."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc import AdaptiveFuzzySlidingMode, AFSMCParameters, make_controller
from afsmc.fuzzy import PAPER_GRID
from afsmc.plant import NOMINAL, drift_and_gain
from afsmc.signals.reference import PAPER_REFERENCE

N = PAPER_GRID.n_rules


def _manual_control(ctrl: AdaptiveFuzzySlidingMode, x, r, z):
    """The AFSMC law written out with numpy from the paper's equations.

    Signs as docs/model/controller.md fixes them.
    """
    q = ctrl.params
    eint, theta, w = ctrl.split_state(z)
    e, ed, ydd = r[:2] - x[:2], r[2:4] - x[2:4], r[4:6]
    a1, a2 = np.array(q.alpha1), np.array(q.alpha2) * q.integral_surface
    s = ed + a1 * e + a2 * eint  # eq. 5
    rho = a1 * ed + a2 * e
    xi = PAPER_GRID.basis(x)  # eq. 19
    f_hat = theta @ xi  # eq. 22
    G_hat = w @ xi  # eq. 23
    u_eq = np.linalg.solve(G_hat, ydd - f_hat + rho + np.array(q.K) * np.array(q.eta) * np.sign(s))
    g_max = np.array(q.g_max)
    u_h = np.sign(s) * (np.array(q.f_max) + g_max @ np.abs(u_eq) + np.abs(ydd) + np.abs(rho))
    mu_nz = 1 - np.exp(-((s / q.blend_width) ** 2))  # eqs. 31–33
    u = u_eq + mu_nz * np.linalg.solve(G_hat, u_h)
    return u, s, xi, u_eq


def test_kernel_equals_the_papers_law_written_out():
    ctrl = make_controller("afsmc")
    rng = np.random.default_rng(0)
    z = ctrl.initial_state(np.zeros(4))
    _, theta, w = ctrl.split_state(z)
    theta += rng.normal(scale=0.5, size=theta.shape)
    w += rng.normal(scale=0.05, size=w.shape)
    for k in range(20):
        x = rng.uniform(-0.4, 0.4, 4)
        r = PAPER_REFERENCE(0.37 * k)
        step = ctrl.step(0.0, 1e-3, x, r, z)
        u, s, xi, u_eq = _manual_control(ctrl, x, r, z)
        np.testing.assert_allclose(step.u, u, rtol=1e-10)
        np.testing.assert_allclose(step.diagnostics[:2], s, rtol=1e-12)
        # eqs. 24–25 with forward Euler over Ts = 1 ms (no bound is active here)
        _, theta1, w1 = ctrl.split_state(step.state)
        np.testing.assert_allclose(theta1, theta - 1e-3 * 0.1 * s[:, None] * xi, rtol=1e-12)
        expected_w = w - 1e-3 * 0.01 * s[:, None, None] * u_eq[None, :, None] * xi
        np.testing.assert_allclose(w1, expected_w, rtol=1e-12)


def test_default_initial_estimate_is_the_nominal_control_direction():
    ctrl = make_controller("afsmc")
    _, theta, w = ctrl.split_state(ctrl.initial_state(np.zeros(4)))
    assert np.all(theta == 0)
    _, G0 = drift_and_gain(np.zeros(4), NOMINAL.as_array())
    np.testing.assert_allclose(w @ PAPER_GRID.basis(np.full(4, 0.3)), G0, rtol=1e-12)


def test_adaptation_off_leaves_the_parameters_unchanged():
    ctrl = make_controller("afsmc", adaptation_scale=0.0)
    z = ctrl.initial_state(np.zeros(4))
    step = ctrl.step(0.0, 1e-3, np.array([0.2, 0.2, 0, 0]), PAPER_REFERENCE(0.0), z)
    np.testing.assert_array_equal(step.state[2:], z[2:])
    assert step.diagnostics[2] == 0
    assert step.diagnostics[3] == 0


def test_projection_keeps_every_consequent_inside_omega():
    ctrl = make_controller("afsmc", adaptation_scale=1e7, theta_bound=2.0, w_bound=1.5)
    z = ctrl.initial_state(np.zeros(4))
    x = np.array([0.3, -0.3, 0.5, 0.5])
    for k in range(5):
        z = ctrl.step(k * 1e-3, 1e-3, x, PAPER_REFERENCE(k * 1e-3), z).state
    _, theta, w = ctrl.split_state(z)
    assert np.abs(theta).max() == pytest.approx(2.0)
    assert np.abs(w).max() <= 1.5


def test_guard_rejects_an_update_that_would_make_G_hat_singular():
    # |det G0| = 16/9 ≈ 1.78: with det_min above it every update of w is refused
    ctrl = make_controller("afsmc", adaptation_scale=1e6, det_min=1.8)
    z = ctrl.initial_state(np.zeros(4))
    x = np.array([0.1, 0.0, 0.0, 0.0])
    step = ctrl.step(0.0, 1e-3, x, PAPER_REFERENCE(0.0), z)
    np.testing.assert_array_equal(ctrl.split_state(step.state)[2], ctrl.split_state(z)[2])
    loose = make_controller("afsmc", adaptation_scale=1e6, det_min=0.0)
    moved = loose.step(0.0, 1e-3, x, PAPER_REFERENCE(0.0), z)
    assert not np.array_equal(loose.split_state(moved.state)[2], ctrl.split_state(z)[2])


def _lyapunov_run(scale: float, steps: int = 3000, Ts: float = 1e-3, flip_sign: bool = False):
    """Run the AFSMC (hitting off) on a plant that its fuzzy systems represent exactly.

    ÿ = f*(x) + G*(x) u with f* = Θ*ξ, G* = W*ξ: the minimum approximation errors ζ_f, ζ_G of §5
    are zero, so along the run V of eq. 27 obeys V̇ = −Σ K_i η_Δi |s_i| ≤ 0.
    """
    gamma, beta = 20.0, 2.0
    ctrl = AdaptiveFuzzySlidingMode(
        AFSMCParameters(
            gamma=gamma,
            beta=beta,
            hitting=False,
            theta_bound=1e3,
            w_bound=1e3,
            adaptation_scale=scale,
            K=5.0,
        )
    )
    if flip_sign:  # bypass validation: the packed gains of eqs. 24–25 with the wrong sign
        p = ctrl.parameters()
        p[14:20] *= -1.0
    rng = np.random.default_rng(7)
    theta_star = rng.normal(scale=1.0, size=(2, N))
    _, G0 = drift_and_gain(np.zeros(4), NOMINAL.as_array())
    w_star = G0[:, :, None] + rng.normal(scale=0.1, size=(2, 2, N))

    def deriv(x, u):
        xi = PAPER_GRID.basis(x)
        return np.concatenate([x[2:], theta_star @ xi + (w_star @ xi) @ u])

    x = np.array([0.2, 0.2, 0.0, 0.0])
    z = ctrl.initial_state(x)
    V, rate = [], []
    for k in range(steps):
        _, theta, w = ctrl.split_state(z)
        step = ctrl.step(k * Ts, Ts, x, PAPER_REFERENCE(k * Ts), z)
        s = step.diagnostics[:2]
        V.append(
            0.5 * s @ s
            + np.sum((theta - theta_star) ** 2) / (2 * gamma)
            + np.sum((w - w_star) ** 2) / (2 * beta)
        )
        rate.append(-np.sum(5.0 * 0.02 * np.abs(s)))  # the predicted V̇ = −Σ K η_Δ |s_i|
        z, u = step.state, step.u
        k1 = deriv(x, u)
        k2 = deriv(x + Ts / 2 * k1, u)
        k3 = deriv(x + Ts / 2 * k2, u)
        k4 = deriv(x + Ts * k3, u)
        x = x + Ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(V), np.array(rate)


def test_adaptive_laws_make_V_of_eq_27_non_increasing():
    """Each sample, ΔV = Ts V̇ with V̇ = −Σ K η_Δ |s_i| ≤ 0 (Theorem 1 with ζ = 0), to O(Ts²)."""
    Ts = 1e-3
    V, rate = _lyapunov_run(scale=1.0, Ts=Ts)
    increments = np.diff(V)
    assert increments.max() < 0.0
    # measured: |ΔV − Ts V̇| ≤ 6.6e-8 (the O(Ts²) of the sampled loop); a wrong sign gives 4.6e-5
    np.testing.assert_allclose(increments, Ts * rate[:-1], atol=1e-6, rtol=0)


def test_with_the_adaptive_laws_sign_flipped_V_departs_from_the_theorem():
    """The check above can fail: θ̇ = +γ s ξ (the wrong sign) breaks ΔV = Ts V̇."""
    Ts = 1e-3
    V, rate = _lyapunov_run(scale=1.0, steps=1500, Ts=Ts, flip_sign=True)
    assert np.abs(np.diff(V) - Ts * rate[:-1]).max() > 1e-5


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gamma", -0.1),
        ("alpha1", 0.0),
        ("blend", "fuzzy"),
        ("blend_width", -1.0),
        ("theta_bound", 0.0),
        ("g_max", [1, 2, 3]),
        ("hitting", 1),
        ("K", float("nan")),
    ],
)
def test_bad_parameters_are_named(field, value):
    with pytest.raises((ValueError, TypeError), match=field):
        make_controller("afsmc", **{field: value})


def test_unknown_parameter_is_named():
    with pytest.raises(TypeError, match="gama"):
        make_controller("afsmc", gama=0.1)
