"""The learning AFSMC (afsmc-cl): its basis, projection, composite term, convergence, metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from afsmc.controller import STATUS_OK
from afsmc.learning_afsmc import LearningAFSMC, LearningParameters, make_afsmc_cl
from afsmc.learning_layout import state_offsets
from afsmc.partition_basis import PartitionBasis, uniform_basis
from afsmc.plant import NOMINAL, drift_and_gain
from afsmc.registry import make_controller
from afsmc.signals.reference import EXCITING_REFERENCE
from study.sim.learning_metrics import (
    LEARNING_COLUMNS,
    ReplayMismatchError,
    learning_metrics,
    learning_trace,
)
from study.sim.simulator import SimulationSettings, simulate

X0 = np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _gaussian(x: float, c: float, s: float) -> float:
    return math.exp(-0.5 * ((x - c) / s) ** 2)


def test_partition_basis_is_normalised_product_of_memberships() -> None:
    basis = uniform_basis((0, 2), [(-0.6, 0.6), (-2.0, 2.0)], (7, 3))
    assert basis.n_rules == 21
    spacing = 1.2 / 6
    assert basis.widths[0][0] == pytest.approx(0.42 * spacing)
    rng = np.random.default_rng(1)
    for x in rng.uniform(-1, 1, size=(20, 4)):
        xi = basis.basis(x)
        assert xi.sum() == pytest.approx(1.0, abs=1e-12)
        assert np.all(xi >= 0)
        a = np.array(
            [_gaussian(x[0], c, w) for c, w in zip(basis.centres[0], basis.widths[0], strict=True)]
        )
        b = np.array(
            [_gaussian(x[2], c, w) for c, w in zip(basis.centres[1], basis.widths[1], strict=True)]
        )
        expected = np.outer(a / a.sum(), b / b.sum()).ravel()  # input 1 slowest
        np.testing.assert_allclose(xi, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "overrides",
    [{}, {"basis": "paper"}, {"angle_sets": 2, "rate_sets": 1}, {"angle_sets": 1, "rate_sets": 1}],
)
def test_kernel_forms_the_basis_and_its_sums_as_partition_basis_does(
    overrides: dict[str, object],
) -> None:
    """The kernel forms ξ_f from its prefix products front to back (a faster order of the
    same products): its f̂ and ‖ξ_f‖² equal sequential sums over :class:`PartitionBasis`'s ξ,
    bit for bit."""
    controller = make_afsmc_cl(**overrides)
    n_f = controller.f_basis.n_rules
    rng = np.random.default_rng(7)
    p = controller.parameters()
    out = np.empty(10)
    for x in rng.uniform(-0.8, 0.8, size=(25, 4)):
        z = controller.initial_state(np.concatenate([x, np.zeros(4)]))
        z[2 : 2 + 2 * n_f] = rng.uniform(-5.0, 5.0, 2 * n_f)
        controller.estimates(x, np.zeros(6), z, p, out)
        xi = controller.f_basis.basis(x)
        f0 = f1 = norm = 0.0
        for l, a in enumerate(xi):  # the kernel's order: l = 0, 1, …
            f0 += z[2 + l] * a
            f1 += z[2 + n_f + l] * a
            norm += a * a
        assert (out[0], out[1], out[8]) == (f0, f1, norm)


def test_neighbouring_sets_cross_near_one_half() -> None:
    basis = uniform_basis((0,), [(-1.0, 1.0)], (5,))
    midway = 0.25  # between the centres 0 and 0.5
    mu = np.array(
        [_gaussian(midway, c, w) for c, w in zip(basis.centres[0], basis.widths[0], strict=True)]
    )
    assert mu[2] == pytest.approx(mu[3])
    assert 0.45 < mu[2] < 0.55


def test_partition_basis_refuses_bad_input() -> None:
    with pytest.raises(ValueError, match="increasing"):
        PartitionBasis((0,), ((0.0, 0.0),), ((1.0, 1.0),))
    with pytest.raises(ValueError, match="widths"):
        PartitionBasis((0,), ((0.0, 1.0),), ((1.0, -1.0),))
    with pytest.raises(ValueError, match="distinct"):
        PartitionBasis((0, 0), ((0.0,), (0.0,)), ((1.0,), (1.0,)))


def test_paper_basis_weighs_each_rule_about_one_in_625() -> None:
    controller = make_afsmc_cl(basis="paper")
    assert controller.n_rules == (625, 625)
    assert controller.f_norm == pytest.approx(1 / 625, rel=0.05)
    learner = make_afsmc_cl()
    assert learner.f_norm > 50 * controller.f_norm


def test_parameters_are_validated_by_name() -> None:
    with pytest.raises(ValueError, match=r"afsmc-cl\.delta.*\(0, 1\)"):
        LearningParameters(delta=1.0)
    with pytest.raises(ValueError, match=r"afsmc-cl\.anchor"):
        LearningParameters(anchor="nowhere")
    with pytest.raises(ValueError, match=r"afsmc-cl\.angle_sets"):
        LearningParameters(angle_sets=0)
    with pytest.raises(TypeError, match="unknown parameter"):
        make_afsmc_cl(gain=1.0)


def _anchor_ratio(controller: LearningAFSMC, z: np.ndarray, x: np.ndarray) -> float:
    """‖G₀⁻¹ΔĜ‖₂ = ‖G₀⁻¹Ĝ − I‖₂ at x, Ĝ read through the probe."""
    out = np.zeros(10)
    controller.estimates(x, np.zeros(6), z, controller.parameters(), out)
    G_hat = out[2:6].reshape(2, 2)
    _, G0 = drift_and_gain(x[:4], NOMINAL.as_array())
    return float(np.linalg.norm(np.linalg.solve(G0, G_hat) - np.eye(2), 2))


def test_projection_keeps_the_gain_correction_inside_its_ball() -> None:
    delta = 0.3
    controller = make_afsmc_cl(beta=1e6, delta=delta)  # huge steps: the projection must act
    p = controller.parameters()
    rng = np.random.default_rng(7)
    z = controller.initial_state(X0)
    u, diag = np.zeros(2), np.zeros(4)
    worst_before = 0.0
    for k in range(300):
        x = np.concatenate([rng.uniform(-0.6, 0.6, 2), rng.uniform(-2, 2, 2), np.zeros(4)])
        r = rng.uniform(-1, 1, 6)
        assert controller.kernel(k * 1e-3, 1e-3, x, r, z, p, u, diag) == STATUS_OK
        gain = controller.split_state(z)["gain"]
        worst_before = max(worst_before, float(np.max(np.linalg.norm(gain, axis=(0, 1)))))
    assert worst_before == pytest.approx(1 - delta, rel=1e-12)  # the ball's edge was reached
    for x in rng.uniform(-1.2, 1.2, size=(200, 4)):
        state = np.concatenate([x, np.zeros(4)])
        assert _anchor_ratio(controller, z, state) <= 1 - delta + 1e-12


def _prediction_error(controller: LearningAFSMC, z: np.ndarray, x: np.ndarray) -> np.ndarray:
    """ε of the filtered identifier from the state z (module afsmc.learning_kernel, step 4)."""
    n_f, n_g = controller.n_rules
    at = state_offsets(n_f, n_g)
    theta = controller.split_state(z)["theta"]
    gain = controller.split_state(z)["gain"].reshape(4, n_g)
    xi_bar = z[at["basis_filter"] : at["basis_filter"] + n_f]
    phi = z[at["gain_regressor"] : at["gain_regressor"] + 8 * n_g].reshape(2, 4, n_g)
    rate = z[at["rate_filter"] : at["rate_filter"] + 2]
    inputs = z[at["input_filter"] : at["input_filter"] + 2]
    predicted = theta @ xi_bar + inputs + np.einsum("kl,ikl->i", gain, phi)
    return (x[2:4] - rate) / controller.params.tau - predicted


def _closed_loop(
    controller: LearningAFSMC, f_true, T: float = 20.0, dt: float = 1e-3
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Euler-integrate q̈ = f_true(x) + G₀(q) u with the kernel at every step; returns the
    prediction errors, f and f̂ along the run."""
    p = controller.parameters()
    z = controller.initial_state(X0)
    x = X0.copy()
    u, diag, out = np.zeros(2), np.zeros(4), np.zeros(10)
    errors, fs, estimates = [], [], []
    substeps = 10
    for k in range(round(T / dt)):
        r = EXCITING_REFERENCE(k * dt)
        controller.estimates(x, r, z, p, out)
        fs.append(f_true(x))
        estimates.append(out[0:2].copy())
        errors.append(_prediction_error(controller, z, x))
        assert controller.kernel(k * dt, dt, x, r, z, p, u, diag) == STATUS_OK
        for _ in range(substeps):
            _, G0 = drift_and_gain(x[:4], NOMINAL.as_array())
            acc = f_true(x) + G0 @ u
            x[0:2] += dt / substeps * x[2:4]
            x[2:4] += dt / substeps * acc
    return errors, fs, estimates


def _representable(controller: LearningAFSMC) -> tuple[np.ndarray, object]:
    """A drift f* = θ*ᵀ ξ_f(x) exactly in the span of the controller's basis."""
    rng = np.random.default_rng(3)
    smooth = drift_and_gain  # θ* fitted to the nominal drift, so f* is plant-like
    n_f = controller.n_rules[0]
    states = np.column_stack([rng.uniform(-0.6, 0.6, (4000, 2)), rng.uniform(-2, 2, (4000, 2))])
    xi = controller.f_basis.basis(states)
    f = np.array([smooth(s, NOMINAL.as_array())[0] for s in states])
    theta = np.linalg.lstsq(xi.T @ xi + 1e-6 * np.eye(n_f), xi.T @ f, rcond=None)[0].T
    return theta, lambda x: theta @ controller.f_basis.basis(x[:4])


def test_f_hat_converges_where_f_is_representable_by_the_basis() -> None:
    # G is the nominal G₀ here, so the gain correction is held at 0 (β = 0): learned jointly,
    # M absorbs part of f along one trajectory and f̂ settles near 0.15 instead (measured)
    controller = make_afsmc_cl(angle_sets=5, beta=0.0)  # 225 rules: a shorter test
    _, f_true = _representable(controller)
    _, fs, estimates = _closed_loop(controller, f_true)
    f, f_hat = np.array(fs), np.array(estimates)
    half = len(f) // 2
    ratio = np.sqrt(np.sum((f[half:] - f_hat[half:]) ** 2) / np.sum(f[half:] ** 2))
    first = np.sqrt(np.sum((f[:half] - f_hat[:half]) ** 2) / np.sum(f[:half] ** 2))
    assert ratio < 0.08
    assert ratio < 0.6 * first  # it is still converging, not merely starting close


def test_composite_term_reduces_the_prediction_error() -> None:
    base = {"angle_sets": 5}
    with_term = make_afsmc_cl(**base)
    without = make_afsmc_cl(**base, composite=1e-9)  # the filters run, their term is nil
    _, f_true = _representable(with_term)
    rms = []
    for controller in (with_term, without):
        errors, _, _ = _closed_loop(controller, f_true, T=10.0)
        tail = np.array(errors[len(errors) // 2 :])
        rms.append(float(np.sqrt(np.mean(tail**2))))
    assert rms[0] < 0.3 * rms[1]


def test_learning_metrics_of_both_afsmcs_on_the_exciting_reference() -> None:
    plant = NOMINAL.scaled(m1=2.0)
    settings = SimulationSettings(T=20.0)
    rows = {}
    for name in ("afsmc", "afsmc-cl"):
        controller = make_controller(name)
        result = simulate(controller, plant, X0, settings=settings, reference=EXCITING_REFERENCE)
        assert result.success
        rows[name] = learning_metrics(learning_trace(controller, result, X0, settings, plant))
        assert set(rows[name]) == set(LEARNING_COLUMNS)
    assert rows["afsmc"]["f_error_ratio"] == pytest.approx(1.0, abs=1e-3)  # learns nothing
    assert rows["afsmc"]["xi_f_mean"] == pytest.approx(1 / 625, rel=0.05)
    assert rows["afsmc-cl"]["f_error_ratio"] < 0.5
    assert rows["afsmc-cl"]["gain_mismatch_ratio"] < rows["afsmc"]["gain_mismatch_ratio"]
    assert 0.5 < rows["afsmc-cl"]["learned_share"] <= 1.0


def test_replay_refuses_a_run_it_does_not_reproduce() -> None:
    controller = make_controller("afsmc-cl")
    settings = SimulationSettings(T=1.0, noise_q=1e-3, noise_qdot=1e-2, noise_seed=5)
    result = simulate(controller, NOMINAL, X0, settings=settings)
    learning_trace(controller, result, X0, settings, NOMINAL)  # with noise: reproduced
    other = SimulationSettings(T=1.0, noise_q=1e-3, noise_qdot=1e-2, noise_seed=6)
    with pytest.raises(ReplayMismatchError, match="differs"):
        learning_trace(controller, result, X0, other, NOMINAL)
    with pytest.raises(ValueError, match="no estimate probe"):
        learning_trace(make_controller("lqr"), result, X0, settings, NOMINAL)
