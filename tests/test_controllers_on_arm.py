"""fsmc, afsmc and sta-smc on the two-link arm (``nominal_model = "arm"``).

Each builds on the arm's own model, says it serves the arm's family, packs other parameters
than on the pendulum while its pendulum build is the one of before, refuses a bad
``nominal_model`` by name, passes the contract checks that apply to a plant other than the
pendulum, and tracks the arm's own reference in a closed loop of 5 s.

The tracking bound. The fuzzy controllers' blend (eqs. 31–33, φ = 0.05) lets s drift inside
|s| ≲ φ, where only η K = 0.02 acts; outside two widths μ_NZ ≈ 0.98 and the whole hitting
control (eq. 26) pushes s back. With s = ė + α1 e (α1 = 2) a loop that works as designed
keeps its error within 2 φ / α1 = 0.05 rad in RMS over the tail, the study's own
``track_band`` (:func:`study.sim.metrics.compute_metrics`); the reference swings over 0 … π/3 and
0 … π/2 rad, so an untracked run is an order of magnitude off. The STA has no layer; it is
held to the same band.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from afsmc.adaptive import make_afsmc
from afsmc.checks import check_controller
from afsmc.fuzzy import GaussianGrid
from afsmc.nominal_fit import DEFAULT_RIDGE, fit_plant_model, plant_grid
from afsmc.plants.registry import get_plant
from afsmc.registry import make_controller
from baselines.fuzzy_smc import make_fsmc
from baselines.sta_lyapunov import moreno_osorio_rate_limit
from baselines.sta_plant import plant_perturbation
from baselines.super_twisting import levant_condition, make_sta_smc, sta_arm_kernel, sta_kernel
from study.sim.simulator import SimulationSettings, simulate

CONTROLLERS = ("fsmc", "afsmc", "sta-smc")
TRACK_BAND = 2 * 0.05 / 2.0
"""2 φ / α1 rad (module docstring)."""
NOT_APPLICABLE = {
    "check_closed_loop_stays_upright": "runs the nominal pendulum: the arm's run is below",
}


@pytest.fixture(scope="module")
def on_arm() -> dict[str, Any]:
    return {name: make_controller(name, nominal_model="arm") for name in CONTROLLERS}


@pytest.mark.parametrize("name", CONTROLLERS)
def test_builds_on_the_arm_and_serves_its_family(name: str, on_arm: dict[str, Any]) -> None:
    controller = on_arm[name]
    assert controller.plant_family == "arm"
    assert make_controller(name).plant_family == "pendulum"
    pendulum = make_controller(name, nominal_model="paper").parameters()
    arm = controller.parameters()
    assert arm.shape != pendulum.shape or not np.array_equal(arm, pendulum)
    assert controller.describe()["nominal_model"] == "arm"


@pytest.mark.parametrize("name", CONTROLLERS)
def test_the_pendulum_default_is_unchanged(name: str) -> None:
    default, explicit = make_controller(name), make_controller(name, nominal_model="paper")
    assert default.parameters().tobytes() == explicit.parameters().tobytes()
    assert default.describe() == explicit.describe()
    assert "nominal_model" not in default.describe()  # descriptions (and fingerprints) as before
    assert type(default).kernel is default.kernel


@pytest.mark.parametrize("name", CONTROLLERS)
@pytest.mark.parametrize("bad", ["stiff", "rigid", 3])
def test_a_bad_nominal_model_is_refused_by_name(name: str, bad: object) -> None:
    with pytest.raises(ValueError, match="nominal_model"):
        make_controller(name, nominal_model=bad)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_contract_checks_that_apply(name: str, on_arm: dict[str, Any]) -> None:
    results = check_controller(on_arm[name], expected_failed_checks=NOT_APPLICABLE, on_fail=None)
    failed = [(r.check_name, r.exception) for r in results if r.status == "failed"]
    assert not failed
    assert sum(r.status == "passed" for r in results) >= len(results) - len(NOT_APPLICABLE)


@pytest.mark.parametrize("name", CONTROLLERS)
def test_tracks_the_arm_reference(name: str, on_arm: dict[str, Any]) -> None:
    result = simulate(
        on_arm[name], plant_model="arm", x0=(0, 0, 0, 0), settings=SimulationSettings(T=5)
    )
    assert result.success, result.message
    tail = result.time >= 2.5
    rms = float(np.sqrt(np.mean(result.errors[tail] ** 2)))
    assert rms < TRACK_BAND, f"{name}: tail RMS {rms:.3g} rad"
    amplitude = get_plant("arm").reference["amplitude"]
    assert rms < 0.2 * min(amplitude)


def test_the_fuzzy_grid_spans_the_arm_ranges_per_input() -> None:
    grid = plant_grid("arm")
    ranges = get_plant("arm").fuzzy_ranges
    assert grid.n_sets == 5
    assert grid.n_rules == 625
    for row, (low, high) in zip(grid.centre_array, ranges, strict=True):
        assert row[0] == low
        assert row[-1] == high
    spacing = np.diff(grid.centre_array, axis=1)[:, 0]
    np.testing.assert_allclose(grid.width_array[:, 0], 0.6 * spacing)
    # ξ is still a partition of unity, and per-input grids agree with normalised inputs
    x = np.array([[0.3, 1.0, -2.0, 4.5], [-0.2, 1.75, 4.0, -6.0]])
    xi = grid.basis(x)
    np.testing.assert_allclose(xi.sum(axis=1), 1.0)
    unit = GaussianGrid(tuple(np.linspace(-1.0, 1.0, 5)), 0.6 * 0.5)
    centre = np.array([(lo + hi) / 2 for lo, hi in ranges])
    half = np.array([(hi - lo) / 2 for lo, hi in ranges])
    np.testing.assert_allclose(unit.basis((x - centre) / half), xi, rtol=1e-12)


def test_per_input_grids_are_validated() -> None:
    with pytest.raises(ValueError, match="input_centres"):
        GaussianGrid((), 1.0, 2, ((0.0, 1.0), (0.0,)), (1.0, 1.0))
    with pytest.raises(ValueError, match="one per input"):
        GaussianGrid((), 1.0, 2, ((0.0, 1.0),), (1.0,))
    with pytest.raises(ValueError, match="centres"):
        GaussianGrid((0.0,), 1.0, 1, ((0.0, 1.0),), (1.0,))


def test_fsmc_fits_the_arm_model() -> None:
    fsmc = make_fsmc(nominal_model="arm")
    packed = tuple(float(v) for v in get_plant("arm").packed())
    fit = fit_plant_model("arm", packed, plant_grid("arm"), DEFAULT_RIDGE)
    assert fsmc.fit is fit  # cached per process
    assert np.all(fit.holdout_rms < 0.1 * fit.holdout_scale)
    assert fsmc.params.theta_bound >= np.abs(fit.theta).max()
    assert fsmc.params.w_bound >= np.abs(fit.w).max()


def test_afsmc_starts_from_the_arm_model() -> None:
    afsmc = make_afsmc(nominal_model="arm")
    _, theta, w = afsmc.split_state(afsmc.initial_state(np.zeros(4)))
    arm = get_plant("arm")
    _, G0 = arm.drift_and_gain(np.zeros(4), arm.packed())
    assert not np.any(theta)
    np.testing.assert_array_equal(w, np.broadcast_to(np.asarray(G0)[:, :, None], w.shape))
    assert afsmc.params.f_max[1] > 16.0
    assert afsmc.params.w_bound >= np.abs(G0).max()
    nominal = make_afsmc(nominal_model="arm", initial_model="nominal")
    _, theta, _ = nominal.split_state(nominal.initial_state(np.zeros(4)))
    np.testing.assert_array_equal(theta, make_fsmc(nominal_model="arm").fit.theta)
    with pytest.raises(ValueError, match="membership_width"):
        make_controller("afsmc", nominal_model="arm", membership_width=0.5)


def test_sta_gains_on_the_arm_satisfy_both_conditions() -> None:
    sta = make_sta_smc(nominal_model="arm")
    assert sta.kernel is sta_arm_kernel
    assert type(sta).kernel is sta_kernel
    bound = plant_perturbation("arm")
    assert 0 < bound.gamma_min < 1 < bound.gamma_max
    (k1, _), (k2, _) = sta.params.applied_gains
    assert levant_condition(k1, k2, bound.L, bound.gamma_min, bound.gamma_max)
    assert moreno_osorio_rate_limit(k1, k2, bound.gamma_min) > bound.L
    mo = make_sta_smc(nominal_model="arm", gains="moreno-osorio")
    (k1, _), (k2, _) = mo.params.applied_gains
    limit = moreno_osorio_rate_limit(k1, k2, bound.gamma_min)
    assert math.isclose(limit, 2 * bound.L, rel_tol=1e-9)
