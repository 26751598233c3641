"""A quadratic strict Lyapunov certificate for the super-twisting algorithm (Moreno & Osorio).

J. A. Moreno and M. Osorio, "Strict Lyapunov functions for the super-twisting algorithm",
IEEE Trans. Automatic Control 57(4):1035–1040, 2012, prove the STA

    ẋ1 = −k1 |x1|^½ sgn x1 + x2,   ẋ2 = −k2 sgn x1 + ρ,   |ρ| ≤ L                      (MO-1)

(ρ any measurable perturbation in that class) finite-time stable with the quadratic form

    V = ζᵀ P ζ,   ζ = (|x1|^½ sgn x1, x2),   P = Pᵀ > 0.                               (MO-2)

The derivation below is this module's own (the paper was not at hand; its equation numbers
are not quoted). Away from x1 = 0, ζ̇1 = ẋ1 / (2 |x1|^½), so

    ζ̇ = |ζ1|⁻¹ (A ζ + B ρ̃),   A = [[−k1/2, ½], [−k2, 0]],   B = (0, 1)ᵀ,   ρ̃ = |ζ1| ρ,   (MO-3)

and the perturbation class becomes the sector ρ̃² ≤ L² ζ1² = L² (C ζ)², C = (1, 0). Then

    |ζ1| V̇ = ζᵀ (AᵀP + PA) ζ + 2 ζᵀ P B ρ̃ ≤ −ζᵀ Q ζ   for every admissible ρ̃

holds, by the S-procedure (lossless for one quadratic constraint) with its multiplier scaled
into P, if and only if the LMI

    [[AᵀP + PA + L² CᵀC + Q,  P B],
     [Bᵀ P,                   −1 ]]  ≤ 0,   P > 0, Q > 0                                (MO-4)

is feasible; then V̇ ≤ −|x1|^{−½} ζᵀ Q ζ, Moreno and Osorio's strict decrease. By the
bounded-real lemma a P solving (MO-4) with some Q > 0 exists if and only if A is Hurwitz
(k1, k2 > 0) and the H∞ norm of G(s) = C (sI − A)⁻¹ B = 1 / (2 s² + k1 s + k2) is below
1 / L. The minimum over ω of |k2 − 2 ω² + i k1 ω|² is k2² if k1² ≥ 4 k2 and
k1² k2 / 2 − k1⁴ / 16 otherwise, so the certificate holds if and only if L < L*, with

    L*(k1, k2) = k2                              if k1² ≥ 4 k2,
                 k1 (k2 / 2 − k1² / 16)^½        if k1² < 4 k2,                         (MO-5)

equivalently (the two branches meet at k1 = 2 √L)

    k2 > L   and   ( k1 ≥ 2 √L   or   k2 > k1² / 8 + 2 L² / k1² ).                      (MO-6)

So for k1 ≥ 2 √L the bare k2 > L suffices; below it k2 must grow as 2 L² / k1². Levant's
condition (:func:`~baselines.super_twisting.levant_condition`) implies (MO-6): its
k1² ≥ 4 L ΓM (k2 + L) / (Γm² (Γm k2 − L)) exceeds 4 L / Γm², so Γm k1 > 2 √L, and it
asks Γm k2 > L; near Γm k2 = L it needs k1 → ∞ where (MO-6) does not. A quadratic V cannot
certify every stable setting: k1 = 1.5 √L, k2 = 1.1 L, a common tuning, has L* = 0.96 L
in (MO-5), although the STA converges with it (R. Seeber and M. Horn, "Stability proof for
a well-established super-twisting parameter setting", Automatica 84, 2017, proved
that with a non-quadratic argument).

P is built from the Riccati equation of (MO-4) at equality, AᵀP + PA + P B Bᵀ P + L² CᵀC +
Q = 0 (its stabilising solution, Q = ε I), the ε that maximises the rate below chosen from a
grid. With λ(·) the eigenvalues, |ζ1| ≤ ‖ζ‖ and ‖ζ‖² ≥ V / λmax(P) give
V̇ ≤ −γ V^½, γ = λmin(Q) / λmax(P)^½, hence convergence to x1 = x2 = 0 within

    T ≤ 2 V(ζ0)^½ / γ.                                                                  (MO-7)

An uncertain constant control coefficient (ṡ = δ − γ_c v with γ_c ∈ [Γm, ΓM], the
sta-smc's M_ii) turns (k1, k2) into (γ_c k1, γ_c k2); L* of (MO-5) increases with γ_c, so
the certificate for the whole range is the one at γ_c = Γm (``gamma_min``). A time-varying
γ_c, which needs one P for all of them, is not covered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Certificate", "moreno_osorio_certificate", "moreno_osorio_rate_limit", "sta_matrices"]

_B = np.array([[0.0], [1.0]])
_CTC = np.array([[1.0, 0.0], [0.0, 0.0]])


def sta_matrices(k1: float, k2: float) -> tuple[np.ndarray, np.ndarray]:
    """A and B of (MO-3): ζ̇ = |ζ1|⁻¹ (A ζ + B ρ̃).

    Parameters
    ----------
    k1, k2 : float
        STA gains.

    Returns
    -------
    A : ndarray, shape (2, 2)
    B : ndarray, shape (2, 1)
    """
    return np.array([[-k1 / 2, 0.5], [-k2, 0.0]]), _B.copy()


def _check(name: str, value: float, strict: bool) -> float:
    ok = math.isfinite(value) and (value > 0 if strict else value >= 0)
    if not ok:
        expected = "a finite number > 0" if strict else "a finite number ≥ 0"
        raise ValueError(f"moreno_osorio_certificate.{name}: got {value!r}, expected {expected}")
    return float(value)


def moreno_osorio_rate_limit(k1: float, k2: float, gamma_min: float = 1.0) -> float:
    """L* of (MO-5): the largest perturbation-rate bound a quadratic V certifies.

    Parameters
    ----------
    k1, k2 : float
        STA gains (> 0).
    gamma_min : float
        Lower bound Γm of the control coefficient (> 0); the gains act as Γm k1, Γm k2.

    Returns
    -------
    float
        L*: the certificate holds for every L < L* (and for no L ≥ L*).

    Raises
    ------
    ValueError
        If a gain or ``gamma_min`` is not a finite positive number.
    """
    a = _check("gamma_min", gamma_min, True) * _check("k1", k1, True)
    b = gamma_min * _check("k2", k2, True)
    if a * a >= 4 * b:
        return b
    return a * math.sqrt(b / 2 - a * a / 16)


@dataclass(frozen=True)
class Certificate:
    """What :func:`moreno_osorio_certificate` found for (k1, k2, L).

    Attributes
    ----------
    holds : bool
        True iff L < L* (MO-5), i.e. a P > 0 solving (MO-4) with Q > 0 exists.
    margin : float
        L* / L (> 1 iff it holds; ∞ for L = 0).
    rate_limit : float
        L* of (MO-5).
    P : ndarray, shape (2, 2) or None
        The Lyapunov matrix of V = ζᵀPζ (None if it fails).
    Q : ndarray, shape (2, 2) or None
        The decay matrix of V̇ ≤ −|x1|^{−½} ζᵀQζ (None if it fails).
    rate : float
        γ = λmin(Q) / λmax(P)^½ of V̇ ≤ −γ V^½ (NaN if it fails).
    gains : (float, float)
        The gains the certificate is for (Γm k1, Γm k2).
    L : float
        The perturbation-rate bound.
    """

    holds: bool
    margin: float
    rate_limit: float
    P: np.ndarray | None
    Q: np.ndarray | None
    rate: float
    gains: tuple[float, float]
    L: float

    def lyapunov(self, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        """V = ζᵀ P ζ of (MO-2) at the points (x1, x2).

        Raises
        ------
        ValueError
            If the certificate does not hold (there is no P).
        """
        if self.P is None:
            raise ValueError(
                f"Certificate.P: got None (L = {self.L:g} ≥ L* = {self.rate_limit:g}), "
                "expected a certificate that holds"
            )
        z1 = np.sqrt(np.abs(x1)) * np.sign(x1)
        x2 = np.asarray(x2, dtype=np.float64)
        P = self.P
        return np.asarray(P[0, 0] * z1 * z1 + 2 * P[0, 1] * z1 * x2 + P[1, 1] * x2 * x2)

    def time_bound(self, x1: float, x2: float) -> float:
        """T ≤ 2 V(ζ0)^½ / γ of (MO-7), s (∞ if the certificate does not hold)."""
        if not self.holds:
            return math.inf
        return 2 * math.sqrt(float(self.lyapunov(np.array(x1), np.array(x2)))) / self.rate


def _riccati(A: np.ndarray, L: float, eps: float) -> np.ndarray | None:
    """Stabilising P of AᵀP + PA + PBBᵀP + L²CᵀC + εI = 0, or None if there is none.

    From the stable invariant subspace (X1; X2) of the Hamiltonian [[A, BBᵀ], [−Q0, −Aᵀ]],
    Q0 = L²CᵀC + εI: P = X2 X1⁻¹ (4 × 4, solved directly: the general solver costs more).
    """
    Q0 = L * L * _CTC + eps * np.eye(2)
    H = np.block([[A, _B @ _B.T], [-Q0, -A.T]])
    values, vectors = np.linalg.eig(H)
    stable = vectors[:, values.real < 0]
    if stable.shape[1] != 2 or np.min(np.abs(values.real)) < 1e-12 * np.max(np.abs(values)):
        return None  # eigenvalues on the imaginary axis: the H∞ bound is not met
    X1, X2 = stable[:2], stable[2:]
    if abs(np.linalg.det(X1)) < 1e-14:
        return None
    P = np.real(X2 @ np.linalg.inv(X1))
    P = (P + P.T) / 2
    closed = np.linalg.eigvals(A + _B @ _B.T @ P).real
    if not (np.all(np.isfinite(P)) and np.all(closed < 0) and np.linalg.eigvalsh(P).min() > 0):
        return None
    return P


def moreno_osorio_certificate(
    k1: float, k2: float, L: float, gamma_min: float = 1.0
) -> Certificate:
    """Moreno and Osorio's quadratic certificate (MO-4) for the STA (MO-1), with P and the rate.

    Parameters
    ----------
    k1, k2 : float
        STA gains (> 0).
    L : float
        Bound on |ρ| (≥ 0), the rate of the lumped perturbation.
    gamma_min : float
        Lower bound Γm of the control coefficient (> 0); the certificate is for Γm k1, Γm k2.

    Returns
    -------
    Certificate
        ``holds`` from (MO-5); when it holds, P > 0 and Q = εI > 0 satisfy (MO-4) (checked:
        the LMI's largest eigenvalue is ≤ 0 to rounding), and ``rate`` gives (MO-7).

    Raises
    ------
    ValueError
        If a gain, ``L`` or ``gamma_min`` is not a finite number in range.
    """
    L = _check("L", L, False)
    limit = moreno_osorio_rate_limit(k1, k2, gamma_min)
    a, b = gamma_min * k1, gamma_min * k2
    holds = limit > L
    margin = limit / L if L > 0 else math.inf
    if not holds:
        return Certificate(False, margin, limit, None, None, math.nan, (a, b), L)
    A, _ = sta_matrices(a, b)
    best: tuple[float, np.ndarray, float] | None = None
    for eps in limit * limit * np.logspace(-6, 1, 36):
        P = _riccati(A, L, float(eps))
        if P is None:
            continue
        rate = float(eps) / math.sqrt(float(np.linalg.eigvalsh(P).max()))
        if best is None or rate > best[0]:
            best = (rate, P, float(eps))
    if best is None:  # pragma: no cover - (MO-5) says a P exists; the grid missed every ε
        raise ArithmeticError(
            f"moreno_osorio_certificate: L = {L:g} < L* = {limit:g} but no ε of the grid "
            "gave a stabilising Riccati solution; expected one"
        )
    rate, P, eps = best
    return Certificate(True, margin, limit, P, eps * np.eye(2), rate, (a, b), L)
