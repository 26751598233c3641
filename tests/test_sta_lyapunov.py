"""Moreno–Osorio certificate: (MO-5)/(MO-6) against the H∞ norm, the LMI (MO-4), and V along
simulated STA trajectories under worst-case perturbations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.sta_lyapunov import (
    moreno_osorio_certificate,
    moreno_osorio_rate_limit,
    sta_matrices,
)
from baselines.super_twisting import design_gains, levant_condition


def _hinf_inverse(k1: float, k2: float) -> float:
    """1 / ‖1 / (2 s² + k1 s + k2)‖∞ on a dense frequency grid (independent of (MO-5))."""
    w = np.linspace(0.0, 4 * math.sqrt(k2) + 10, 400_001)
    return float(np.min(np.abs(k2 - 2 * w**2 + 1j * k1 * w)))


_GAINS = [(3.0, 1.5), (1.0, 3.0), (0.5, 10.0), (10.0, 2.0), (4.0, 4.0)]


@pytest.mark.parametrize(("k1", "k2"), _GAINS)
def test_rate_limit_is_the_inverse_hinf_norm_of_the_sector_loop(k1: float, k2: float) -> None:
    assert moreno_osorio_rate_limit(k1, k2) == pytest.approx(_hinf_inverse(k1, k2), rel=1e-6)


def test_the_two_forms_of_the_condition_agree() -> None:
    rng = np.random.default_rng(3)
    for _ in range(2000):
        L = float(rng.uniform(0.1, 10))
        k1, k2 = float(rng.uniform(0.1, 4 * math.sqrt(L))), float(rng.uniform(0.1, 3 * L))
        mo6 = k2 > L and (k1 >= 2 * math.sqrt(L) or k2 > k1**2 / 8 + 2 * L**2 / k1**2)
        assert (moreno_osorio_rate_limit(k1, k2) > L) == mo6


def test_a_holding_certificate_solves_the_lmi() -> None:
    L = 1.0
    cert = moreno_osorio_certificate(3.0, 1.5, L)
    assert cert.holds
    assert cert.margin == pytest.approx(1.5)
    assert cert.P is not None
    assert cert.Q is not None
    assert np.linalg.eigvalsh(cert.P).min() > 0
    assert np.linalg.eigvalsh(cert.Q).min() > 0
    A, B = sta_matrices(3.0, 1.5)
    C = np.array([[1.0, 0.0]])
    P = cert.P
    lmi = np.block([[A.T @ P + P @ A + L**2 * C.T @ C + cert.Q, P @ B], [B.T @ P, -np.eye(1)]])
    assert np.linalg.eigvalsh(lmi).max() <= 1e-9 * np.abs(lmi).max()  # (MO-4)


def test_certificate_fails_outside_and_just_inside_holds() -> None:
    L = 2.0
    limit = moreno_osorio_rate_limit(1.5 * math.sqrt(L), 1.1 * L)
    assert limit < L  # the common k1 = 1.5 √L, k2 = 1.1 L: no quadratic V
    assert not moreno_osorio_certificate(1.5 * math.sqrt(L), 1.1 * L, L).holds
    assert not moreno_osorio_certificate(100.0, 0.99 * L, L).holds  # k2 ≤ L never
    assert moreno_osorio_certificate(2 * math.sqrt(L), 1.01 * L, L).holds  # k1 = 2√L: k2 > L
    near = moreno_osorio_certificate(1.5 * math.sqrt(L), 1.1 * L, 0.999 * limit)
    assert near.holds
    assert near.P is not None
    assert near.rate > 0
    # an uncertain coefficient γ ∈ [Γm, ΓM] acts as the gains times Γm
    assert not moreno_osorio_certificate(2 * math.sqrt(L), 1.2 * L, L, gamma_min=0.8).holds


def test_levant_gains_are_inside_the_certificate() -> None:
    rng = np.random.default_rng(5)
    for _ in range(40):
        L, gm = float(rng.uniform(0.1, 50)), float(rng.uniform(0.5, 1.0))
        k1, k2 = design_gains(L, gm, 2 - gm)
        assert levant_condition(k1, k2, L, gm, 2 - gm)
        assert moreno_osorio_certificate(k1, k2, L, gm).holds


def test_bad_input_names_the_field() -> None:
    with pytest.raises(ValueError, match=r"moreno_osorio_certificate\.L: got -1"):
        moreno_osorio_certificate(1.0, 1.0, -1.0)
    with pytest.raises(ValueError, match=r"moreno_osorio_certificate\.k2: got 0"):
        moreno_osorio_rate_limit(1.0, 0.0)


def _simulate(k1: float, k2: float, L: float, worst: str, dt: float = 2e-5, T: float = 3.0):
    """V along the Euler-integrated STA (MO-1) from x = (1, 0) with ρ the worst perturbation:
    ``"V"``: ρ = L sgn ∂V/∂x2 (the largest V̇), ``"s"``: ρ = L sgn x1 (Levant's majorant)."""
    cert = moreno_osorio_certificate(k1, k2, L)
    assert cert.P is not None
    P = cert.P
    x1, x2 = 1.0, 0.0
    n = int(T / dt)
    V = np.empty(n)
    for k in range(n):
        sign = math.copysign(1.0, x1) if x1 != 0 else 0.0
        z1 = math.sqrt(abs(x1)) * sign
        grad = P[0, 1] * z1 + P[1, 1] * x2
        rho = L * (math.copysign(1.0, grad) if worst == "V" else sign)
        V[k] = P[0, 0] * z1 * z1 + 2 * P[0, 1] * z1 * x2 + P[1, 1] * x2 * x2
        x1, x2 = x1 + dt * (-k1 * math.sqrt(abs(x1)) * sign + x2), x2 + dt * (-k2 * sign + rho)
    return cert, V, dt


@pytest.mark.parametrize("worst", ["V", "s"])
def test_v_decreases_along_trajectories_at_the_certified_rate(worst: str) -> None:
    cert, V, dt = _simulate(3.0, 1.5, 1.0, worst)
    above = 1e-6 * V[0] < V  # above the Euler discretisation's floor
    assert np.all(np.diff(V)[above[:-1]] < 0)
    # V̇ ≤ −γ V^½ integrates to V(t)^½ ≤ V(0)^½ − γ t / 2 (MO-7)
    t = np.arange(V.size) * dt
    envelope = np.sqrt(V[0]) - cert.rate * t / 2
    assert np.all(np.sqrt(V[above]) <= envelope[above] + 1e-9)
    assert not above[-1]  # it gets there, within the bound (MO-7)
    assert t[np.argmax(~above)] < cert.time_bound(1.0, 0.0)
