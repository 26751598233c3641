"""Baselines: model-based SMC (eq. 15), LQR on the linearised plant, fuzzy SMC with a frozen fit."""

from __future__ import annotations

import control
import numpy as np
import pytest

from afsmc.fuzzy import PAPER_GRID
from afsmc.plant import NOMINAL, PendulumParameters, acceleration, drift_and_gain
from afsmc.registry import make_controller
from baselines.fuzzy_smc import FIT_SEED, fit_nominal_model, model_targets, sample_region
from baselines.lqr import LinearQuadraticRegulator, LQRParameters
from study.sim.result import SimulationResult
from study.sim.simulator import SimulationSettings, simulate

TS = 1e-3
MISMATCH = NOMINAL.scaled(m1=2)


def _tail_rms(result: SimulationResult, t0: float = 10.0) -> float:
    """RMS of both tracking errors over t ≥ t0 (inf if the run failed before the end)."""
    if not result.success:
        return float("inf")
    return float(np.sqrt(np.mean(result.errors[result.time >= t0] ** 2)))


# --- model-based SMC (paper eq. 15, sign slip fixed: docs/model/controller.md) ---------------


@pytest.fixture(scope="module", params=[1.0, 2.0], ids=["K=1", "K=2"])
def smc_run(request: pytest.FixtureRequest) -> tuple[float, SimulationResult]:
    K = request.param
    return K, simulate(make_controller("smc", K=K), NOMINAL, settings=SimulationSettings(T=1.0))


def test_smc_reaches_the_band_in_finite_time(smc_run: tuple[float, SimulationResult]) -> None:
    # On the exact model ṡ = −K sgn s, so |s| falls by K Ts per sample and reaches the
    # chattering band |s| ≤ 1.5 K Ts at t ≈ |s(0)|/K; afterwards it stays there (measured:
    # max |s| after the reach = 1.00 K Ts for K = 1 and 2).
    K, result = smc_run
    s = result.sliding
    band = 1.5 * K * TS
    for i in range(2):
        predicted = abs(s[0, i]) / K
        reach = int(np.argmax(np.abs(s[:, i]) <= band))
        assert reach > 0
        assert predicted - 2 * TS <= reach * TS <= predicted + TS
        assert np.abs(s[reach:, i]).max() <= band


def test_smc_sliding_rate_is_minus_K_sgn_s(smc_run: tuple[float, SimulationResult]) -> None:
    K, result = smc_run
    s = result.sliding
    # exactly at every sample, from the plant: ṡ = ÿ_d − q̈(x, u) + α1 ė = −K sgn s (eq. 6)
    p = NOMINAL.as_array()
    for k in range(0, len(result.time) - 1, 7):
        x, u, r = result.states[k], result.inputs[k], result.reference[k]
        s_dot = r[4:6] - acceleration(x, u, np.zeros(2), p) + 2.0 * (r[2:4] - x[2:4])
        np.testing.assert_allclose(s_dot, -K * np.sign(s[k]), rtol=0, atol=1e-9)
    # over one sample, by finite differences, before the reach (measured ≤ 1.7e-3 K)
    for i in range(2):
        reach = int(np.argmax(np.abs(s[:, i]) <= 1.5 * K * TS))
        s_dot = np.diff(s[:reach, i]) / TS
        np.testing.assert_allclose(s_dot, -K * np.sign(s[: reach - 1, i]), rtol=0, atol=5e-3 * K)


def test_smc_uses_the_nominal_model_not_the_plant() -> None:
    x, r = np.array([0.2, -0.1, 0.3, -0.2]), np.array([0.0, 0.3, 0.2, 0.0, 0.0, -0.3])
    nominal = make_controller("smc").step(0.0, TS, x, r, np.zeros(2)).u
    believer = make_controller("smc", nominal=MISMATCH).step(0.0, TS, x, r, np.zeros(2)).u
    assert not np.allclose(nominal, believer, rtol=0.05)


def test_smc_boundary_layer_is_smooth() -> None:
    # sat(s/φ) instead of sgn s removes the chattering: total variation of u, measured
    # 6.1e4 N (sgn) vs 1.0e2 N (φ = 0.05) over the paper's 20 s case.
    runs = [simulate(make_controller(name)) for name in ("smc", "smc-boundary")]
    tv = [np.abs(np.diff(run.inputs, axis=0)).sum() for run in runs]
    assert all(run.success for run in runs)
    assert tv[1] < tv[0] / 100


# --- mass mismatch --------------------------------------------------------------------------


def test_doubled_pendulum_mass_changes_f_and_G() -> None:
    X = sample_region(50, np.random.default_rng(FIT_SEED + 1))
    true, nominal = model_targets(X, MISMATCH), model_targets(X, NOMINAL)
    relative = np.linalg.norm(true - nominal, axis=0) / np.linalg.norm(nominal, axis=0)
    assert np.all(relative[[0, 1, 2, 5]] > 0.05)  # f1, f2, g11, g22 (g12, g21 are small)


@pytest.mark.parametrize(("name", "K"), [("smc", 1.0), ("smc", 3.0), ("smc-boundary", 3.0)])
def test_model_based_smc_degrades_under_mismatch(name: str, K: float) -> None:
    # Measured tail RMS (nominal → m1 doubled): smc K=1: 4.1e-5 → falls at t = 2.2 s;
    # smc K=3: 2.5e-4 → 4.9e-4; smc-boundary K=3: 1.5e-5 → 9.6e-3.
    controller = make_controller(name, K=K)
    nominal = _tail_rms(simulate(controller, NOMINAL))
    mismatched = _tail_rms(simulate(controller, MISMATCH))
    assert np.isfinite(nominal)
    assert mismatched > 1.5 * nominal


# --- LQR -------------------------------------------------------------------------------------


@pytest.mark.parametrize("plant", [NOMINAL, MISMATCH], ids=["nominal", "m1x2"])
def test_lqr_linearisation_is_the_analytic_one(plant: PendulumParameters) -> None:
    # About x = 0 (docs/model/plant.md):
    # H = m1 l² (4/3) − k I, Z ≈ −m1 g l q, N = −(m1 l/(m0 + m1)) I
    ctrl = LinearQuadraticRegulator(nominal=plant)
    k = plant.m1**2 * plant.l**2 / (plant.m0 + plant.m1)
    h = plant.m1 * plant.l**2 * 4 / 3 - k
    A = np.zeros((4, 4))
    A[0:2, 2:4] = np.eye(2)
    A[2:4, 0:2] = plant.m1 * plant.g * plant.l / h * np.eye(2)
    B = np.vstack([np.zeros((2, 2)), -plant.m1 * plant.l / (plant.m0 + plant.m1) / h * np.eye(2)])
    np.testing.assert_allclose(ctrl.A, A, rtol=0, atol=1e-4)  # forward differences, eps 1e-6
    np.testing.assert_allclose(ctrl.B, B, rtol=0, atol=1e-6)


def test_lqr_gain_is_control_lqr_and_stabilises() -> None:
    params = LQRParameters(Q=(30.0, 50.0, 2.0, 1.0), R=((0.02, 0.005), (0.005, 0.01)))
    ctrl = LinearQuadraticRegulator(params)
    K, _, poles = control.lqr(ctrl.A, ctrl.B, params.Q_matrix, params.R_matrix)
    np.testing.assert_array_equal(ctrl.K, K)
    eigenvalues = np.linalg.eigvals(ctrl.A - ctrl.B @ ctrl.K)
    assert np.all(eigenvalues.real < 0)
    np.testing.assert_allclose(np.sort_complex(eigenvalues), np.sort_complex(poles), atol=1e-8)
    default = make_controller("lqr")
    assert np.all(np.linalg.eigvals(default.A - default.B @ default.K).real < 0)


def test_lqr_feedforward_holds_the_linear_models_trajectory() -> None:
    # On x = x_d the feedback vanishes and B u_ff = ÿ_d − A_acc x_d (the acceleration rows).
    ctrl = make_controller("lqr")
    r = np.array([0.1, -0.2, 0.3, 0.05, -0.4, 0.7])
    u = ctrl.step(0.0, TS, r[0:4], r, ctrl.initial_state(r[0:4])).u
    np.testing.assert_allclose(ctrl.A[2:4] @ r[0:4] + ctrl.B[2:4] @ u, r[4:6], atol=1e-12)


def test_lqr_tracks_the_paper_case() -> None:
    # Measured with the default Q = diag(100, 100, 1, 1), R = diag(0.01, 0.01): tail RMS of
    # (e1, e2) over [10, 20] s = (9.3e-4, 1.29e-3) rad, peak |u| = 19.7 N.
    result = simulate(make_controller("lqr"))
    assert result.success, result.message
    tail = result.errors[result.time >= 10.0]
    assert np.all(np.sqrt(np.mean(tail**2, axis=0)) < 3e-3)
    assert np.abs(result.inputs).max() < 40.0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("Q", ((1, 2, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))),
        ("Q", (1, -1, 1, 1)),
        ("R", (1.0, 0.0)),
        ("R", (1, 2, 3)),
    ],
)
def test_lqr_rejects_bad_weights(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"lqr\.{field}"):
        make_controller("lqr", **{field: value})


# --- fuzzy SMC with a frozen least-squares fit ----------------------------------------------


def test_fuzzy_fit_residual_on_held_out_states() -> None:
    # Measured (ridge 1e-8, 4,000 fit / 1,000 held-out states): held-out RMS 0.089 for f̂
    # (1.4 % of f's standard deviation), 0.011 for every ĝ_ij (9 % of theirs, which vary
    # little); held-out ≈ 1.1× training (no overfit).
    fit = fit_nominal_model()
    print("held-out RMS of the fsmc fit:", fit.summary())
    assert fit_nominal_model() is fit  # cached
    assert np.all(fit.holdout_rms[0:2] < 0.2)
    assert np.all(fit.holdout_rms[2:6] < 0.03)
    assert np.all(fit.holdout_rms / fit.holdout_scale < 0.15)
    assert np.all(fit.holdout_rms < 1.5 * fit.train_rms)
    # and independently of the fit's own bookkeeping, on fresh states:
    X = sample_region(200, np.random.default_rng(7))
    estimate = PAPER_GRID.basis(X) @ np.hstack([fit.theta.T, fit.w.reshape(4, -1).T])
    assert np.sqrt(np.mean((estimate - model_targets(X)) ** 2, axis=0)).max() < 0.2


def test_fsmc_is_the_afsmc_frozen_at_the_fit() -> None:
    ctrl = make_controller("fsmc")
    z0 = ctrl.initial_state(np.zeros(4))
    _, theta, w = ctrl.afsmc.split_state(z0)
    np.testing.assert_array_equal(theta, ctrl.fit.theta)  # the raised bounds clip nothing
    np.testing.assert_array_equal(w, ctrl.fit.w)
    assert ctrl.params.adaptation_scale == 0
    result = simulate(ctrl, settings=SimulationSettings(T=2.0))
    assert result.success
    assert np.all(result.adaptation == 0.0)
    x = np.array([0.2, -0.1, 0.3, -0.2])
    f, G = drift_and_gain(x, NOMINAL.as_array())
    xi = PAPER_GRID.basis(x)
    np.testing.assert_allclose(theta @ xi, f, atol=0.3)
    np.testing.assert_allclose(w @ xi, G, atol=0.05)


# --- nominal model choice and lqr-carriage (the carriage in the state) ----------------------


def test_smc_with_the_rigid_nominal_model_uses_the_rigid_f_and_G() -> None:
    from afsmc import rigid_plant

    x, r = np.array([0.5, -0.4, 0.3, 0.6]), np.array([0.1, 0.2, 0.0, 0.0, 0.0, 0.0])
    ctrl = make_controller("smc", nominal_model="rigid")
    u = ctrl.step(0.0, TS, x, r, np.zeros(2)).u
    assert not np.allclose(u, make_controller("smc").step(0.0, TS, x, r, np.zeros(2)).u)
    # on the exact rigid model, ṡ = −K sgn s: the rigid f + G u gives it, the paper's does not
    f, G = rigid_plant.drift_and_gain(x, NOMINAL.as_array())
    qdd = f + G @ u
    e, edot = r[0:2] - x[0:2], r[2:4] - x[2:4]
    s = edot + 2.0 * e
    np.testing.assert_allclose(r[4:6] - qdd + 2.0 * edot, -np.sign(s), rtol=1e-10)
    with pytest.raises(ValueError, match="nominal_model"):
        make_controller("smc-boundary", nominal_model="stiff")


def test_smc_boundary_with_the_rigid_model_recovers_on_the_rigid_plant() -> None:
    """The 26–56× loss of smc-boundary on the rigid rod is model error: its own model fixes it."""
    settings = SimulationSettings(T=20.0)
    wrong = simulate(make_controller("smc-boundary"), settings=settings, plant_model="rigid")
    right = simulate(
        make_controller("smc-boundary", nominal_model="rigid"),
        settings=settings,
        plant_model="rigid",
    )
    assert _tail_rms(right) < 0.1 * _tail_rms(wrong)


def test_lqr_with_either_nominal_model_has_the_same_gain() -> None:
    K_paper = LinearQuadraticRegulator().K
    K_rigid = LinearQuadraticRegulator(LQRParameters(nominal_model="rigid")).K
    np.testing.assert_allclose(K_rigid, K_paper, rtol=1e-6)


def test_lqr_carriage_gain_is_control_lqr_on_the_full_linearisation() -> None:
    from baselines.lqr_carriage import CarriageLQR

    ctrl = CarriageLQR()
    assert ctrl.A.shape == (8, 8)
    assert ctrl.B.shape == (8, 2)
    # (m0 + m1) ẍc = u1 − m1 l q̈1 linearised: ẍc = (u1 − m1 l (A_q q1 + B_q u1)) / (m0 + m1)
    m0, m1, l = NOMINAL.m0, NOMINAL.m1, NOMINAL.l
    np.testing.assert_allclose(ctrl.B[6, 0], (1 - m1 * l * ctrl.B[2, 0]) / (m0 + m1), rtol=1e-6)
    np.testing.assert_allclose(ctrl.A[6, 0], -m1 * l * ctrl.A[2, 0] / (m0 + m1), rtol=1e-6)
    K, _, _ = control.lqr(ctrl.A, ctrl.B, np.array(ctrl.params.Q), np.array(ctrl.params.R))
    np.testing.assert_allclose(ctrl.K, K, rtol=1e-12)
    assert np.all(ctrl.poles.real < 0)


@pytest.mark.parametrize("plant_model", ["paper", "rigid"])
def test_lqr_carriage_keeps_the_carriage_on_a_track_that_lqr_leaves(plant_model: str) -> None:
    """Paper §6 case with a 5 m half-length track: lqr-carriage stays on it (it needs ±3.3 m
    to tilt the pendulum along the reference), lqr leaves it; both track the angles."""
    settings = SimulationSettings(T=20.0, track_limit=5.0)
    held = simulate(make_controller("lqr-carriage"), settings=settings, plant_model=plant_model)
    assert held.success, held.message
    assert np.abs(held.carriage[:, 0:2]).max() < 5.0
    assert _tail_rms(held) < 2e-2
    # the carriage oscillates about its start instead of drifting: no net travel at the end
    assert np.hypot(*held.carriage[-1, 0:2]) < 3.5
    left = simulate(make_controller("lqr"), settings=settings, plant_model=plant_model)
    assert not left.success
    assert left.cause == "carriage beyond the track limit"


def test_carriage_weight_sets_the_carriage_entries_of_q() -> None:
    light = make_controller("lqr-carriage", carriage_weight=0.1)
    assert np.diag(np.asarray(light.params.Q)).tolist() == [100, 100, 1, 1, 0.1, 0.1, 0.1, 0.1]
    default = make_controller("lqr-carriage")
    assert default.params.Q == make_controller("lqr-carriage", carriage_weight=1.0).params.Q
    with pytest.raises(TypeError, match="carriage_weight: got it with Q"):
        make_controller("lqr-carriage", carriage_weight=0.1, Q=1.0)
    with pytest.raises(ValueError, match=r"carriage_weight: got -1"):
        make_controller("lqr-carriage", carriage_weight=-1)
