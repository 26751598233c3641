"""baselines.computed_torque: the law against a numpy transcription, exact linearisation of
the arm, parameter checks, the controller contract and the closed loop of Slotine & Li's
Ex. 9.2 reference under a 1 ms zero-order hold."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from afsmc.checks import (
    check_closed_loop_holds_on_its_plant,
    check_closed_loop_stays_upright,
    parametrize_with_checks,
    yield_checks,
)
from afsmc.controller import Controller
from afsmc.plants.arm_model import (
    ARM_NOMINAL,
    ArmParameters,
    acceleration,
    acceleration_scalar,
    coriolis_matrix,
    mass_matrix,
)
from baselines.computed_torque import ComputedTorque, CTCParameters, make_ctc_arm

A = ARM_NOMINAL.as_array()


def ex92_reference(t: float) -> np.ndarray:
    """Slotine & Li Ex. 9.2: q_d = (π/6, π/4)(1 − cos 2πt), with its two derivatives."""
    w = 2.0 * math.pi
    c, s = math.cos(w * t), math.sin(w * t)
    amp = np.array([math.pi / 6.0, math.pi / 4.0])
    return np.concatenate([amp * (1.0 - c), amp * w * s, amp * w * w * c])


def closed_loop(
    controller: Controller,
    duration: float,
    ts: float = 1e-3,
    plant: np.ndarray = A,
    reference: Callable[[float], np.ndarray] = ex92_reference,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sampled closed loop on the arm from x0 = 0: classical RK4 over each sample, τ held.

    Returns the sample times, the tracking errors q − q_d at the samples (n, 2) and the
    controller states z after each sample (n + 1, n_z).
    """
    n = round(duration / ts)
    kernel, p = controller.kernel, controller.parameters()
    x8 = np.zeros(8)
    z = controller.initial_state(x8.copy()).copy()
    u, diag = np.zeros(2), np.zeros(4)
    q1 = q2 = w1 = w2 = 0.0
    errors = np.empty((n, 2))
    states = np.empty((n + 1, z.size))
    states[0] = z
    h = 0.5 * ts

    def f(a: float, b: float, c: float, d: float) -> tuple[float, float]:
        return acceleration_scalar(a, b, c, d, u[0], u[1], 0.0, 0.0, plant)

    for k in range(n):
        t = k * ts
        r = reference(t)
        x8[0], x8[1], x8[2], x8[3] = q1, q2, w1, w2
        assert kernel(t, ts, x8, r, z, p, u, diag) == 0
        errors[k] = (q1 - r[0], q2 - r[1])
        a1, b1 = f(q1, q2, w1, w2)
        a2, b2 = f(q1 + h * w1, q2 + h * w2, w1 + h * a1, w2 + h * b1)
        v1, v2 = w1 + h * a1, w2 + h * b1
        a3, b3 = f(q1 + h * v1, q2 + h * v2, w1 + h * a2, w2 + h * b2)
        v1b, v2b = w1 + h * a2, w2 + h * b2
        a4, b4 = f(q1 + ts * v1b, q2 + ts * v2b, w1 + ts * a3, w2 + ts * b3)
        v1c, v2c = w1 + ts * a3, w2 + ts * b3
        q1 += ts / 6.0 * (w1 + 2.0 * v1 + 2.0 * v1b + v1c)
        q2 += ts / 6.0 * (w2 + 2.0 * v2 + 2.0 * v2b + v2c)
        w1 += ts / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        w2 += ts / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        states[k + 1] = z
    return np.arange(n) * ts, errors, states


def _random_arm(rng: np.random.Generator) -> ArmParameters:
    return ARM_NOMINAL.scaled(me=float(rng.uniform(0.5, 2.0)), I1=float(rng.uniform(0.5, 2.0)))


def test_defaults_are_critically_damped_at_10_rad_per_s() -> None:
    q = CTCParameters()
    assert q.Kp == (100.0, 100.0)
    assert q.Kd == (20.0, 20.0)
    for kp, kd in zip(q.Kp, q.Kd, strict=True):
        assert math.sqrt(kp) == pytest.approx(10.0)
        assert kd == pytest.approx(2.0 * math.sqrt(kp))  # ζ = 1


def test_kernel_matches_a_numpy_transcription() -> None:
    rng = np.random.default_rng(11)
    for _ in range(300):
        kp, kd = rng.uniform(1.0, 400.0, 2), rng.uniform(1.0, 60.0, 2)
        nominal = _random_arm(rng)
        a_nom = nominal.as_array()
        c = ComputedTorque(CTCParameters(Kp=tuple(kp), Kd=tuple(kd)), nominal)
        x = np.concatenate([rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5, 5, 2), np.zeros(4)])
        r = rng.uniform(-3.0, 3.0, 6)
        out = c.step(0.1, 1e-3, x, r, c.initial_state(x))
        q, qd = x[0:2], x[2:4]
        e, ed = r[0:2] - q, r[2:4] - qd
        v = r[4:6] + kd * ed + kp * e
        H, C = mass_matrix(q, a_nom), coriolis_matrix(q, qd, a_nom)
        tau = H @ v + C @ qd
        scale = np.abs(H) @ np.abs(v) + np.abs(C) @ np.abs(qd)
        assert np.all(np.abs(out.u - tau) <= 1e-12 * scale)
        np.testing.assert_allclose(out.diagnostics[:2], ed + kp / kd * e, rtol=1e-13, atol=1e-13)
        assert out.diagnostics[2] == out.diagnostics[3] == 0.0
        assert out.state.shape == (0,)
        assert out.status == 0


def test_exact_model_gives_the_linear_error_dynamics() -> None:
    """On the plant it models, ë + K_d ė + K_p e = 0 at every state (continuous time)."""
    rng = np.random.default_rng(12)
    c = make_ctc_arm(Kp=(100.0, 64.0), Kd=(20.0, 16.0))
    kp, kd = np.array(c.params.Kp), np.array(c.params.Kd)
    for _ in range(200):
        x = np.concatenate([rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5, 5, 2), np.zeros(4)])
        r = rng.uniform(-3.0, 3.0, 6)
        u = c.step(0.0, 1e-3, x, r, c.initial_state(x)).u
        qdd = acceleration(x[:4], u, np.zeros(2), A)
        e, ed = r[0:2] - x[0:2], r[2:4] - x[2:4]
        residual = (r[4:6] - qdd) + kd * ed + kp * e
        scale = np.abs(r[4:6]) + np.abs(qdd) + np.abs(kd * ed) + np.abs(kp * e)
        assert np.all(np.abs(residual) <= 1e-11 * scale)


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("Kp", -1.0, "> 0"),
        ("Kp", 0.0, "> 0"),
        ("Kd", (20.0, -3.0), "> 0"),
        ("Kp", (1.0, 2.0, 3.0), "shape"),
        ("Kd", float("nan"), "finite"),
        ("Kp", (100.0, float("inf")), "finite"),
        ("Kd", "fast", "number"),
        ("Kp", True, "number"),
    ],
)
def test_parameters_reject_bad_input_naming_the_field(
    field: str, value: object, expected: str
) -> None:
    with pytest.raises(ValueError, match=rf"ctc-arm\.{field}: got .*{expected}"):
        make_ctc_arm(**{field: value})


def test_factory_overrides_nominal_and_name() -> None:
    heavy = ARM_NOMINAL.scaled(me=1.5)
    c = make_ctc_arm(nominal=heavy, name="ctc-heavy", Kp=49.0, Kd=14.0)
    assert c.name == "ctc-heavy"
    header = c.packed_header()
    assert header is not None
    np.testing.assert_array_equal(header["plant"], heavy.as_array())
    assert header["Kp"] == [49.0, 49.0]
    assert header["lam"] == [3.5, 3.5]
    assert c.describe()["nominal_a"] == tuple(heavy.as_array())
    with pytest.raises(TypeError, match=r"ctc-arm\.nominal"):
        make_ctc_arm(nominal=(3.34, 0.97, 1.04, 0.6))
    with pytest.raises(TypeError, match=r"unknown parameter.*Kq"):
        make_ctc_arm(Kq=1.0)


def test_entry_point_is_declared_in_pyproject() -> None:
    """The line of pyproject.toml (the installed metadata follows at the next install)."""
    import importlib
    import tomllib
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    project = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    target = project["entry-points"]["afsmc_study.controllers"]["ctc-arm"]
    module, attr = target.split(":")
    assert getattr(importlib.import_module(module), attr) is make_ctc_arm


@parametrize_with_checks([make_ctc_arm()])
def test_contract(controller: Controller, check: Callable[[Controller], None]) -> None:
    check(controller)


def test_an_arm_controller_closes_its_contract_loop_on_the_arm() -> None:
    """The controller's family (``plant_family = "arm"``) chooses the closed-loop check."""
    names = {check.__name__ for check in yield_checks(make_ctc_arm())}
    assert check_closed_loop_holds_on_its_plant.__name__ in names
    assert check_closed_loop_stays_upright.__name__ not in names
    assert len(names) == 12  # with the round trip from its description


def _tail(errors: np.ndarray, ts: float, start: float = 1.0) -> np.ndarray:
    return errors[round(start / ts) :]


def test_closed_loop_tracks_ex92_with_the_exact_model() -> None:
    """Exact model, Ts = 1 ms: the only error left is the zero-order hold's, first order in Ts.

    Held for a sample, τ acts on average half a sample late; against a reference whose jerk
    reaches (π/4)(2π)³ ≈ 195 rad/s³ that leaves an error of order (Ts/2)·jerk/K_p ≈ 1e-3 rad
    at Ts = 1 ms (the law itself is exact: the test above). So the peak error halves with Ts,
    the RMS after 1 s is below 1e-3 rad at 1 ms, and the peak is below 1e-3 rad at 0.5 ms.
    """
    _, coarse, _ = closed_loop(make_ctc_arm(), 2.0, ts=1e-3)
    _, fine, _ = closed_loop(make_ctc_arm(), 2.0, ts=5e-4)
    coarse, fine = _tail(coarse, 1e-3), _tail(fine, 5e-4)
    rms = np.sqrt(np.mean(coarse**2, axis=0))
    assert np.all(rms < 1e-3), rms
    assert np.all(np.abs(fine).max(axis=0) < 1e-3), np.abs(fine).max(axis=0)
    ratio = np.abs(coarse).max(axis=0) / np.abs(fine).max(axis=0)
    assert np.all((ratio > 1.8) & (ratio < 2.2)), ratio
    assert np.all(np.abs(coarse).max(axis=0) < 2.5e-3)


def test_a_wrong_nominal_model_tracks_worse() -> None:
    """The packed nominal model is the one used: a 50 % heavier payload in the model costs."""
    _, exact, _ = closed_loop(make_ctc_arm(), 2.0)
    _, wrong, _ = closed_loop(make_ctc_arm(nominal=ARM_NOMINAL.scaled(me=1.5)), 2.0)
    assert np.abs(_tail(wrong, 1e-3)).max() > 2.0 * np.abs(_tail(exact, 1e-3)).max()
