"""Where the AFSMC's estimates start (afsmc/starting_point.py): initial_gain, initial_model."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from afsmc import AdaptiveFuzzySlidingMode, AFSMCParameters, make_controller
from afsmc.adaptive_kernel import basis_and_estimates
from afsmc.adaptive_layout import ROWS_CONSTANT, ROWS_MEASURED
from afsmc.checks import parametrize_with_checks
from afsmc.controller import Controller
from afsmc.fuzzy import PAPER_GRID
from afsmc.nominal_fit import FIT_SEED, fit_nominal_model, model_targets, sample_region
from afsmc.plant import NOMINAL, drift_and_gain
from afsmc.signals.reference import PAPER_REFERENCE
from study.sim.simulator import SimulationSettings, simulate
from study.store import fingerprint

N = PAPER_GRID.n_rules
SHORT = SimulationSettings(T=0.5)


def _G(x: np.ndarray) -> np.ndarray:
    return drift_and_gain(np.ascontiguousarray(x[:4], dtype=np.float64), NOMINAL.as_array())[1]


def _estimates(ctrl: AdaptiveFuzzySlidingMode, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(f̂1, f̂2, ĝ11, ĝ12, ĝ21, ĝ22) at x as the kernel computes them (eqs. 19, 22–23)."""
    xi, mu = np.empty(N), np.empty(4 * 5 + 2 * 25)
    return np.array(basis_and_estimates(np.ascontiguousarray(x), ctrl.parameters(), z, xi, mu))


@parametrize_with_checks(
    [
        make_controller("afsmc", initial_gain="measured"),
        make_controller("afsmc", initial_model="nominal"),
    ]
)
def test_contract(controller: Controller, check: Callable[[Controller], None]) -> None:
    check(controller)


# --- the default is the former behaviour ------------------------------------------------------


def test_default_start_is_the_explicit_origin_start_bit_for_bit() -> None:
    """The defaults equal θ0 = 0, w0 ≡ G(0) given explicitly (the former construction)."""
    default = make_controller("afsmc")
    named = make_controller("afsmc", initial_gain="origin", initial_model="zero")
    theta0 = np.zeros((2, N))
    w0 = np.broadcast_to(_G(np.zeros(4))[:, :, None], (2, 2, N))
    explicit = AdaptiveFuzzySlidingMode(theta0=theta0, w0=w0)
    x0 = np.array([0.5, -0.3, 0.0, 0.0])
    for other in (named, explicit):
        assert default.parameters().tobytes() == other.parameters().tobytes()
        assert default.initial_state(x0).tobytes() == other.initial_state(x0).tobytes()
    assert default.packed_header()["initial_rows_constant"] == ROWS_CONSTANT
    assert default.initial_state(x0).size == 2 + 6 * N
    a, b = simulate(default, x0=x0, settings=SHORT), simulate(explicit, x0=x0, settings=SHORT)
    for name in ("states", "inputs", "adaptation"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    info = default.describe()
    assert (info["initial_gain"], info["initial_model"]) == ("origin", "zero")


# --- initial_gain = "measured" ------------------------------------------------------------------


def test_measured_gain_starts_G_hat_at_G_of_the_first_state() -> None:
    ctrl = make_controller("afsmc", initial_gain="measured")
    x0 = np.array([0.6, -0.7, 0.0, 0.0])
    z0 = ctrl.initial_state(x0)
    _, theta, w = ctrl.split_state(z0)
    G = _G(x0)
    assert np.all(theta == 0)
    for i in range(2):
        for j in range(2):
            assert np.all(w[i, j] == G[i, j])  # every consequent: G(q(0)) itself
    np.testing.assert_array_equal(z0[2 + 6 * N :], G.ravel())  # the drift's reference
    assert not np.allclose(G, _G(np.zeros(4)), atol=0.05)  # so the test can tell the two apart
    for x in (x0, np.array([0.1, 0.2, -0.3, 0.4]), np.zeros(4)):
        # Ĝ(x) = G(q(0)) Σξ: G(q(0)) to the rounding of the partition of unity
        G_hat = _estimates(ctrl, x, z0)[2:6].reshape(2, 2)
        np.testing.assert_allclose(G_hat, G, rtol=4e-15, atol=0)
    assert ctrl.packed_header()["initial_rows_constant"] == ROWS_MEASURED


def test_measured_gain_drift_is_measured_from_the_runs_own_start() -> None:
    ctrl = make_controller("afsmc", initial_gain="measured")
    x0 = np.array([0.5, 0.4, 0.0, 0.0])
    z = ctrl.initial_state(x0)
    w_start = ctrl.split_state(z)[2].copy()
    x = np.concatenate([x0, np.zeros(4)])
    for k in range(3):
        step = ctrl.step(k * 1e-3, 1e-3, x, PAPER_REFERENCE(k * 1e-3), z)
        z = step.state
        w_now = ctrl.split_state(z)[2]
        assert np.linalg.norm(w_now - w_start) > 0
        np.testing.assert_allclose(step.diagnostics[3], np.linalg.norm(w_now - w_start), rtol=1e-10)
    np.testing.assert_array_equal(z[2 + 6 * N :], _G(x0).ravel())  # the kernel leaves it alone


def test_measured_gain_keeps_no_state_between_runs() -> None:
    """One controller, as a study worker reuses it: a run equals a fresh controller's run."""
    reused = make_controller("afsmc", initial_gain="measured")
    a, b = np.array([0.7, 0.2, 0, 0]), np.array([-0.3, 0.6, 0, 0])
    first = simulate(reused, x0=a, settings=SHORT)
    simulate(reused, x0=b, settings=SHORT)
    again = simulate(reused, x0=a, settings=SHORT)
    fresh = simulate(make_controller("afsmc", initial_gain="measured"), x0=a, settings=SHORT)
    for run in (again, fresh):
        assert run.states.tobytes() == first.states.tobytes()
        assert run.adaptation.tobytes() == first.adaptation.tobytes()
    origin = simulate(make_controller("afsmc"), x0=a, settings=SHORT)
    assert not np.array_equal(origin.states, first.states)


def test_measured_gain_refuses_a_start_outside_the_projection_bound() -> None:
    ctrl = make_controller("afsmc", initial_gain="measured", w_bound=1.0)  # |G(0)_ii| = 4/3
    with pytest.raises(ValueError, match=r"AFSMC\.initial_gain.*w_bound = 1"):
        ctrl.initial_state(np.zeros(4))
    with pytest.raises(ValueError, match=r"AFSMC\.initial_gain.*x0"):
        ctrl.initial_state(np.array([np.nan, 0, 0, 0]))


# --- initial_model = "nominal" ------------------------------------------------------------------


def test_nominal_model_starts_at_the_fit_and_still_adapts() -> None:
    ctrl = make_controller("afsmc", initial_model="nominal")
    fit = fit_nominal_model()
    z0 = ctrl.initial_state(np.zeros(4))
    _, theta, w = ctrl.split_state(z0)
    np.testing.assert_array_equal(theta, fit.theta)
    np.testing.assert_array_equal(w, fit.w)
    # f̂ ≈ f and Ĝ ≈ G of the nominal model on the fit's own states
    X = sample_region(4000, np.random.Generator(np.random.PCG64(FIT_SEED)))[:300]
    estimate = np.array([_estimates(ctrl, np.ascontiguousarray(x), z0) for x in X])
    error = estimate - model_targets(X)
    rms = np.sqrt(np.mean(error**2, axis=0))
    assert np.all(rms[0:2] < 0.2)  # rad/s², against f's spread of ≈ 6
    assert np.all(rms[2:6] < 0.03)
    assert ctrl.params.theta_bound >= np.abs(fit.theta).max()  # raised: the fit is not clipped
    assert ctrl.params.w_bound >= np.abs(fit.w).max()
    step = ctrl.step(0.0, 1e-3, np.array([0.2, 0.2, 0, 0]), PAPER_REFERENCE(0.0), z0)
    assert step.diagnostics[2] > 0  # the adaptive laws are on
    assert step.diagnostics[3] > 0
    info = ctrl.describe()
    assert info["initial_model"] == "nominal"
    assert info["initial_fit"]["holdout_rms"] == fit.summary()


def test_nominal_model_keeps_bounds_set_by_hand() -> None:
    fit = fit_nominal_model()
    high = float(np.ceil(max(np.abs(fit.theta).max(), np.abs(fit.w).max()))) + 1.0
    ctrl = make_controller("afsmc", initial_model="nominal", theta_bound=high, w_bound=high)
    assert (ctrl.params.theta_bound, ctrl.params.w_bound) == (high, high)
    with pytest.raises(ValueError, match=r"AFSMC\.theta0"):
        make_controller("afsmc", initial_model="nominal", theta_bound=20.0)


# --- bad values, traceability ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "pattern"),
    [
        (
            {"initial_gain": "first"},
            r"AFSMC\.initial_gain: got 'first', expected 'origin' or 'measured'",
        ),
        (
            {"initial_model": "fit"},
            r"AFSMC\.initial_model: got 'fit', expected 'zero' or 'nominal'",
        ),
        ({"initial_gain": 1}, r"AFSMC\.initial_gain: got 1, expected"),
        (
            {"initial_gain": "measured", "initial_model": "nominal"},
            r"AFSMC\.initial_gain: got 'measured' with initial_model = 'nominal', expected",
        ),
    ],
)
def test_bad_start_values_are_named(overrides: dict, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        make_controller("afsmc", **overrides)


def test_explicit_arrays_that_the_choice_would_set_are_refused() -> None:
    w0 = np.broadcast_to(_G(np.zeros(4))[:, :, None], (2, 2, N))
    with pytest.raises(ValueError, match=r"AFSMC\.w0: given with initial_gain = 'measured'"):
        AdaptiveFuzzySlidingMode(AFSMCParameters(initial_gain="measured"), w0=w0)
    with pytest.raises(ValueError, match=r"AFSMC\.theta0: given with .*initial_model = 'nominal'"):
        AdaptiveFuzzySlidingMode(AFSMCParameters(initial_model="nominal"), theta0=np.zeros((2, N)))
    ramp = np.tile(np.linspace(-1, 1, N), (2, 1))
    with pytest.raises(ValueError, match=r"AFSMC\.theta0: a row holds several values"):
        AdaptiveFuzzySlidingMode(AFSMCParameters(initial_gain="measured"), theta0=ramp)


def test_fsmc_refuses_the_start_fields() -> None:
    for field, value in (("initial_gain", "measured"), ("initial_model", "nominal")):
        with pytest.raises(TypeError, match=rf"fsmc: parameter\(s\) {field} do not apply"):
            make_controller("fsmc", **{field: value})
    assert "initial_gain" not in make_controller("fsmc").describe()


def test_the_fingerprint_covers_the_start() -> None:
    parts = {
        label: fingerprint.controller_parts(make_controller("afsmc", **params))
        for label, params in (
            ("origin", {}),
            ("measured", {"initial_gain": "measured"}),
            ("nominal", {"initial_model": "nominal"}),
        )
    }
    for part in parts.values():
        assert {"afsmc.starting_point", "afsmc.nominal_fit", "afsmc.adaptive"} <= set(part["code"])
    controllers = [fingerprint.fingerprint(p["controller"]) for p in parts.values()]
    assert len(set(controllers)) == 3
    assert parts["measured"]["controller"]["describe"]["initial_gain"] == "measured"
