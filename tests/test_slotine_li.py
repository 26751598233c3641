"""baselines.slotine_li: the regressor against H q̈_r + C q̇_r, the law against a numpy
transcription, parameter checks, the controller contract, and the closed loop of Slotine &
Li's Ex. 9.2 (tracking, the Lyapunov function's parameter part, persistent excitation)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from afsmc.checks import parametrize_with_checks
from afsmc.controller import Controller
from afsmc.plants.arm_model import ARM_NOMINAL, acceleration, coriolis_matrix, mass_matrix
from baselines.slotine_li import (
    SlotineLi,
    SlotineLiParameters,
    arm_regressor,
    make_slotine_li,
)

A = ARM_NOMINAL.as_array()
TS = 1e-3


def ex92_reference(t: float) -> np.ndarray:
    """Slotine & Li Ex. 9.2: q_d = (π/6, π/4)(1 − cos 2πt), with its two derivatives."""
    w = 2.0 * math.pi
    c, s = math.cos(w * t), math.sin(w * t)
    amp = np.array([math.pi / 6.0, math.pi / 4.0])
    return np.concatenate([amp * (1.0 - c), amp * w * s, amp * w * w * c])


def closed_loop(
    controller: Controller, duration: float, ts: float = TS
) -> tuple[np.ndarray, np.ndarray]:
    """Sampled closed loop on the Ex. 9.2 arm from x0 = 0: classical RK4 per sample, τ held.

    Returns the tracking errors q − q_d at the samples (n, 2) and the controller states after
    each sample (n + 1, 4), row 0 being z(0).
    """
    n = round(duration / ts)
    kernel, p = controller.kernel, controller.parameters()
    x8 = np.zeros(8)
    z = controller.initial_state(x8.copy()).copy()
    u, diag, d = np.zeros(2), np.zeros(4), np.zeros(2)
    x = np.zeros(4)
    errors = np.empty((n, 2))
    states = np.empty((n + 1, z.size))
    states[0] = z

    def f(y: np.ndarray) -> np.ndarray:
        return np.concatenate([y[2:], acceleration(y, u, d, A)])

    for k in range(n):
        t = k * ts
        r = ex92_reference(t)
        x8[:4] = x
        assert kernel(t, ts, x8, r, z, p, u, diag) == 0
        errors[k] = x[:2] - r[:2]
        k1 = f(x)
        k2 = f(x + 0.5 * ts * k1)
        k3 = f(x + 0.5 * ts * k2)
        k4 = f(x + ts * k3)
        x = x + ts / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        states[k + 1] = z
    return errors, states


def _regressor(*args: float) -> np.ndarray:
    return np.array(arm_regressor(*args)).reshape(2, 4)


def _random_state(rng: np.random.Generator) -> np.ndarray:
    return np.concatenate([rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5, 5, 2), np.zeros(4)])


def test_regressor_reproduces_the_arm_dynamics() -> None:
    """Y(q, q̇, q̇_r, q̈_r) a = H(q) q̈_r + C(q, q̇) q̇_r at 1,000 random points and arms."""
    rng = np.random.default_rng(21)
    for _ in range(1000):
        a = rng.uniform(-1.0, 1.0, 4) + np.array([3.0, 1.0, 0.0, 0.0])
        q, qd = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-10.0, 10.0, 2)
        qrd, qrdd = rng.uniform(-10.0, 10.0, 2), rng.uniform(-100.0, 100.0, 2)
        Y = _regressor(*q, *qd, *qrd, *qrdd)
        H, C = mass_matrix(q, a), coriolis_matrix(q, qd, a)
        expected = H @ qrdd + C @ qrd
        scale = np.abs(H) @ np.abs(qrdd) + np.abs(C) @ np.abs(qrd)
        assert np.all(np.abs(Y @ a - expected) <= 1e-12 * scale), (Y @ a, expected)
    assert _regressor(0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[1, 0] == 0.0


def _transcription(
    x: np.ndarray, r: np.ndarray, a_hat: np.ndarray, q: SlotineLiParameters, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Slotine & Li eqs. 9.13–9.14 in numpy, with Y written out independently of the kernel."""
    lam, kd, gamma = np.diag(q.Lambda), np.diag(q.KD), np.diag(q.Gamma)
    qq, qd = x[0:2], x[2:4]
    q_tilde, qd_tilde = qq - r[0:2], qd - r[2:4]
    qrd = r[2:4] - lam @ q_tilde
    qrdd = r[4:6] - lam @ qd_tilde
    s = qd - qrd
    c2, s2 = math.cos(qq[1]), math.sin(qq[1])
    Y = np.array(
        [
            [
                qrdd[0],
                qrdd[1],
                c2 * (2 * qrdd[0] + qrdd[1]) - s2 * (qd[1] * qrd[0] + (qd[0] + qd[1]) * qrd[1]),
                s2 * (2 * qrdd[0] + qrdd[1]) + c2 * (qd[1] * qrd[0] + (qd[0] + qd[1]) * qrd[1]),
            ],
            [
                0.0,
                qrdd[0] + qrdd[1],
                c2 * qrdd[0] + s2 * qd[0] * qrd[0],
                s2 * qrdd[0] - c2 * qd[0] * qrd[0],
            ],
        ]
    )
    tau = Y @ a_hat - kd @ s
    a_next = a_hat - dt * gamma @ Y.T @ s
    return tau, a_next, s


def test_kernel_matches_a_numpy_transcription() -> None:
    rng = np.random.default_rng(22)
    for _ in range(300):
        q = SlotineLiParameters(
            Lambda=tuple(rng.uniform(0.5, 40.0, 2)),
            KD=tuple(rng.uniform(1.0, 300.0, 2)),
            Gamma=tuple(rng.uniform(0.0, 1.0, 4)),
            a_hat0=tuple(rng.uniform(-2.0, 4.0, 4)),
        )
        c = SlotineLi(q)
        x, r = _random_state(rng), rng.uniform(-3.0, 3.0, 6)
        a_hat = rng.uniform(-2.0, 4.0, 4)
        dt = float(rng.uniform(1e-4, 1e-2))
        out = c.step(0.2, dt, x, r, a_hat)
        tau, a_next, s = _transcription(x, r, a_hat, q, dt)
        np.testing.assert_allclose(out.u, tau, rtol=1e-11, atol=1e-10)
        np.testing.assert_allclose(out.state, a_next, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out.diagnostics[:2], s, rtol=1e-12, atol=1e-12)
        assert out.diagnostics[2] == pytest.approx(np.linalg.norm(a_next - np.array(q.a_hat0)))
        assert out.diagnostics[3] == 0.0
        assert out.status == 0


def test_with_the_true_parameters_s_obeys_the_stable_error_equation() -> None:
    """â = a: H ṡ + (C + K_D) s = 0 at every state (continuous time, Slotine & Li eq. 9.15)."""
    rng = np.random.default_rng(23)
    c = make_slotine_li(Lambda=(20.0, 12.0), KD=(100.0, 60.0))
    lam, kd = np.array(c.params.Lambda), np.diag(c.params.KD)
    for _ in range(200):
        x, r = _random_state(rng), rng.uniform(-3.0, 3.0, 6)
        out = c.step(0.0, 1e-3, x, r, A.copy())
        qdd = acceleration(x[:4], out.u, np.zeros(2), A)
        s, s_dot = out.diagnostics[:2], qdd - (r[4:6] - lam * (x[2:4] - r[2:4]))
        H, C = mass_matrix(x[:2], A), coriolis_matrix(x[:2], x[2:4], A)
        residual = H @ s_dot + (C + kd) @ s
        scale = np.abs(H) @ np.abs(s_dot) + np.abs(C + kd) @ np.abs(s) + np.abs(out.u).max()
        assert np.all(np.abs(residual) <= 1e-11 * scale)


def test_defaults_are_ex92s() -> None:
    c = make_slotine_li()
    assert c.describe() == {
        "name": "slotine-li",
        "Lambda": (20.0, 20.0),
        "KD": (100.0, 100.0),
        "Gamma": (0.03, 0.05, 0.1, 0.3),
        "a_hat0": (0.0, 0.0, 0.0, 0.0),
    }
    np.testing.assert_array_equal(c.initial_state(np.ones(8)), np.zeros(4))
    start = make_slotine_li(a_hat0=tuple(A), name="sl-warm")
    np.testing.assert_array_equal(start.initial_state(np.zeros(8)), A)
    assert start.name == "sl-warm"
    info = c.information()
    assert "regressor" in info.drift
    assert "unknown" in info.drift
    assert "regressor" in info.gain


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("Lambda", -20.0, "> 0"),
        ("Lambda", 0.0, "> 0"),
        ("KD", (100.0, -1.0), "> 0"),
        ("Gamma", (0.03, 0.05, -0.1, 0.3), "≥ 0"),
        ("Gamma", (0.03, 0.05), "shape"),
        ("a_hat0", (1.0, 2.0, 3.0), "shape"),
        ("KD", (1.0, 2.0, 3.0), "shape"),
        ("Lambda", float("nan"), "finite"),
        ("a_hat0", (0.0, float("nan"), 0.0, 0.0), "finite"),
        ("Gamma", "slow", "number"),
        ("KD", False, "number"),
    ],
)
def test_parameters_reject_bad_input_naming_the_field(
    field: str, value: object, expected: str
) -> None:
    with pytest.raises(ValueError, match=rf"slotine-li\.{field}: got .*{expected}"):
        make_slotine_li(**{field: value})


def test_factory_refuses_a_nominal_model_and_unknown_names() -> None:
    with pytest.raises(TypeError, match=r"nominal.*a_hat0"):
        make_slotine_li(nominal=ARM_NOMINAL)
    with pytest.raises(TypeError, match=r"unknown parameter.*gamma"):
        make_slotine_li(gamma=0.1)


def test_entry_point_is_declared_in_pyproject() -> None:
    """The line of pyproject.toml (the installed metadata follows at the next install)."""
    import importlib
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    target = project["entry-points"]["afsmc_study.controllers"]["slotine-li"]
    module, attr = target.split(":")
    assert getattr(importlib.import_module(module), attr) is make_slotine_li


@parametrize_with_checks(
    [make_slotine_li(), make_slotine_li(a_hat0=tuple(A), name="slotine-li-warm")]
)
def test_contract(controller: Controller, check: Callable[[Controller], None]) -> None:
    check(controller)


def _rms(errors: np.ndarray, start: float, stop: float) -> np.ndarray:
    return np.sqrt(np.mean(errors[round(start / TS) : round(stop / TS)] ** 2, axis=0))


def _parameter_energy(states: np.ndarray, gamma: tuple[float, ...]) -> np.ndarray:
    """½ ãᵀ Γ⁻¹ ã along the run, the parameter part of V = ½ (sᵀ H s + ãᵀ Γ⁻¹ ã)."""
    return 0.5 * np.sum((states - A) ** 2 / np.array(gamma), axis=1)


def test_closed_loop_tracking_error_decays_on_ex92() -> None:
    """Ex. 9.2 from â(0) = 0 and x0 = 0, Ts = 1 ms.

    V = ½ (sᵀ H s + ãᵀ Γ⁻¹ ã) does not increase and s(0) = 0, so the parameter part of V
    stays below its initial value; the error shrinks as â learns. The RMS error over the last
    second of 5 s is below that of the first second and below 1e-2 rad: the estimation error
    left after 5 s (most of it along a1, the least excited direction: see the next test)
    acts as a torque Y ã of a few N m against K_D = 100 and Λ = 20.
    """
    c = make_slotine_li()
    errors, states = closed_loop(c, 5.0)
    first, last = _rms(errors, 0.0, 1.0), _rms(errors, 4.0, 5.0)
    assert np.all(last < first), (first, last)
    assert np.all(last < 1e-2), last
    assert np.all(np.isfinite(states))
    energy = _parameter_energy(states, c.params.Gamma)
    assert energy[-1] < energy[0]
    assert energy.max() <= energy[0] * (1 + 1e-6)


def test_the_true_parameters_are_kept() -> None:
    """From â(0) = a the loop stays on the reference: only the hold's error is left (≪ 1e-3
    rad), and â drifts from a by the little that error feeds the adaptation."""
    errors, states = closed_loop(make_slotine_li(a_hat0=tuple(A)), 5.0)
    assert np.all(_rms(errors, 1.0, 5.0) < 1e-3)
    assert np.linalg.norm(states[-1] - A) < 0.05


def test_ex92_reference_is_persistently_but_weakly_exciting() -> None:
    """The Gram matrix W = ∫ Y_dᵀ Y_d dt over a period of the reference has full rank, so â
    converges to a in the end; the slowest rate of the averaged adaptation, λ_min(Γ^½ W Γ^½)
    / K_D per second, is far below 1/(20 s): â is not expected near a within 20 s."""
    c = make_slotine_li()
    n = 2000
    W = np.zeros((4, 4))
    for k in range(n):
        r = ex92_reference(k / n)
        Y = _regressor(r[0], r[1], r[2], r[3], r[2], r[3], r[4], r[5])
        W += Y.T @ Y / n
    eig = np.linalg.eigvalsh(W)
    assert eig[0] > 1e-4 * eig[-1]
    g = np.sqrt(np.array(c.params.Gamma))
    rates = np.linalg.eigvalsh(g[:, None] * W * g[None, :]) / c.params.KD[0]
    assert rates[0] > 0
    assert rates[0] < 0.1 / 20.0


def test_estimate_approaches_the_true_parameters_over_20_s() -> None:
    """The parameter part of V keeps falling from 5 s to 20 s (â → a, slowly)."""
    c = make_slotine_li()
    errors, states = closed_loop(c, 20.0)
    energy = _parameter_energy(states, c.params.Gamma)
    k5, k10 = round(5.0 / TS), round(10.0 / TS)
    assert energy[-1] < energy[k10] < energy[k5] < energy[0]
    assert np.all(_rms(errors, 19.0, 20.0) <= _rms(errors, 4.0, 5.0))
