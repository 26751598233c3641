"""sta-smc: Levant's condition, the gains that satisfy it, finite-time convergence at Ts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from afsmc.registry import make_controller
from baselines.matched_gain import measure_family
from baselines.sta_lyapunov import moreno_osorio_certificate, moreno_osorio_rate_limit
from baselines.super_twisting import (
    MO_BOX,
    MO_MARGIN,
    design_gains,
    levant_condition,
    levant_rate_limit,
    moreno_osorio_gains,
    perturbation_rate_bound,
)
from study.sim.simulator import SimulationSettings, simulate


def test_condition_reduces_to_the_1998_form_and_rejects_weak_gains() -> None:
    L = 3.0
    for k2 in (3.5, 6.0, 30.0):
        lam2 = 4 * L * (k2 + L) / (k2 - L)  # Levant 1998: α > C, λ² ≥ 4C(α + C)/(α − C)
        assert levant_condition(math.sqrt(lam2) * 1.001, k2, L)
        assert not levant_condition(math.sqrt(lam2) * 0.999, k2, L)
    assert not levant_condition(100.0, 0.9 * L, L)  # k2 ≤ L never suffices
    assert not levant_condition(100.0, 3.5, L, gamma_min=0.8)  # k2 Γm ≤ L


def test_default_gains_satisfy_the_condition_with_the_family_bounds() -> None:
    beta = measure_family().beta
    L = perturbation_rate_bound()
    assert 5.0 < L < 100.0
    controller = make_controller("sta-smc")
    k1, k2 = controller.params.k1[0], controller.params.k2[0]
    assert (k1, k2) == pytest.approx(design_gains(L, 1 - beta, 1 + beta))
    assert levant_condition(k1, k2, L, 1 - beta, 1 + beta)
    assert not levant_condition(0.9 * k1, k2, L, 1 - beta, 1 + beta)


def _scalar_sta(k1: float, k2: float, L: float, T: float = 4.0, dt: float = 1e-4) -> np.ndarray:
    """|s| of ṡ = −k1|s|^½ sgn s + w, ẇ = −k2 sgn s + L sgn s (the perturbation against it)."""
    s, w = 1.0, 0.0
    out = np.empty(int(T / dt))
    for n in range(out.size):
        sign = math.copysign(1.0, s) if s != 0 else 0.0
        s, w = s + dt * (-k1 * math.sqrt(abs(s)) * sign + w), w + dt * (L - k2) * sign
        out[n] = abs(s)
    return out


def test_gains_inside_the_condition_converge_under_the_worst_perturbation() -> None:
    L = 2.0
    k1, k2 = design_gains(L)
    assert np.max(_scalar_sta(k1, k2, L)[-5000:]) < 1e-3
    assert np.min(_scalar_sta(k1, 0.5 * L, L)[-5000:]) > 0.1  # k2 < L: never converges


def _time_bound(k1: float, k2: float, s0: float) -> float:
    """Finite-time bound of the unperturbed STA from V = ζᵀPζ (Moreno & Osorio 2012).

    ζ = (|s|^½ sgn s, w) obeys ζ̇ = |ζ1|⁻¹ A ζ, A = [[−k1/2, ½], [−k2, 0]]; with
    AᵀP + PA = −I, V̇ ≤ −‖ζ‖ ≤ −V^½ / λmax(P)^½, so T ≤ 2 λmax(P)^½ V(0)^½ (here w(0) = 0).
    """
    A = np.array([[-k1 / 2, 0.5], [-k2, 0.0]])
    P = solve_continuous_lyapunov(A.T, -np.eye(2))
    return 2 * math.sqrt(np.linalg.eigvalsh(P).max() * P[0, 0] * abs(s0))


@pytest.mark.parametrize("Ts", [1e-3, 5e-4])
def test_converges_in_finite_time_on_the_nominal_plant(Ts: float) -> None:
    controller = make_controller("sta-smc")
    k1, k2 = controller.params.k1[0], controller.params.k2[0]
    result = simulate(controller, settings=SimulationSettings(T=5.0, Ts=Ts))
    assert result.success
    s, t = result.sliding[:, :2], result.time
    band = 10 * k2 * Ts**2  # the Euler-discretised STA keeps s within O(k2 Ts²)
    for i in range(2):
        bound = _time_bound(k1, k2, s[0, i])
        assert abs(s[0, i]) > 100 * band  # starts well outside the band
        outside = np.nonzero(np.abs(s[:, i]) > band)[0]
        assert t[outside[-1]] < bound  # enters the band before the bound and stays
        assert t[outside[-1]] < 0.2  # (the Lyapunov bound is loose: it enters in ~50 ms)


def test_band_scales_with_the_square_of_the_sample_period() -> None:
    peaks = []
    for Ts in (1e-3, 5e-4):
        result = simulate(make_controller("sta-smc"), settings=SimulationSettings(T=3.0, Ts=Ts))
        peaks.append(np.max(np.abs(result.sliding[result.time >= 1.0, :2])))
    assert 3.0 < peaks[0] / peaks[1] < 5.0


def test_gain_scale_multiplies_both_gains_where_they_are_packed() -> None:
    base = make_controller("sta-smc")
    scaled = make_controller("sta-smc", gain_scale=0.25)
    (k1, _), (k2, _) = base.params.applied_gains
    (s1, _), (s2, _) = scaled.params.applied_gains
    assert (s1, s2) == pytest.approx((0.25 * k1, 0.25 * k2))
    assert scaled.params.k1 == base.params.k1  # the designed gains themselves are kept
    assert scaled.describe()["k1"] == (s1, s1)
    assert "gain_scale" not in base.describe()  # the default's description is unchanged
    with pytest.raises(ValueError, match=r"gain_scale: got 0"):
        make_controller("sta-smc", gain_scale=0)


def test_levant_rate_limit_is_where_the_condition_stops_holding() -> None:
    for k1, k2, gm, gM in ((26.8, 54.5, 0.758, 1.242), (5.0, 4.0, 1.0, 1.0), (3.0, 9.0, 0.6, 1.5)):
        limit = levant_rate_limit(k1, k2, gm, gM)
        assert 0 < limit < gm * k2
        assert levant_condition(k1, k2, limit * (1 - 1e-9), gm, gM)
        assert not levant_condition(k1, k2, limit * (1 + 1e-9), gm, gM)
    with pytest.raises(ValueError, match=r"levant_rate_limit\.gamma_max: got 0\.5"):
        levant_rate_limit(1.0, 1.0, 0.8, 0.5)


@pytest.mark.parametrize(
    ("args", "field", "value"),
    [
        ((0.0,), "L", "0.0"),
        ((-1.0,), "L", "-1.0"),
        ((math.nan,), "L", "nan"),
        ((math.inf,), "L", "inf"),
        ((2.0, 0.0), "gamma_min", "0.0"),
        ((2.0, 0.8, 0.5), "gamma_max", "0.5"),
        ((2.0, 0.8, math.inf), "gamma_max", "inf"),
    ],
)
def test_design_gains_names_the_argument_out_of_range(
    args: tuple[float, ...], field: str, value: str
) -> None:
    with pytest.raises(ValueError, match=rf"design_gains\.{field}: got {value}, expected a finite"):
        design_gains(*args)


def test_rate_bound_grows_with_the_box_and_rejects_an_empty_one() -> None:
    small = perturbation_rate_bound(1.0, q_max=0.3, qdot_max=0.5, points=3)
    assert perturbation_rate_bound(10.0, q_max=0.3, qdot_max=0.5, points=3) > small
    assert perturbation_rate_bound(1.0, q_max=0.3, qdot_max=2.0, points=3) > small
    with pytest.raises(ValueError, match=r"perturbation_rate_bound\.qdot_max: got 0"):
        perturbation_rate_bound(1.0, qdot_max=0.0)


def test_moreno_osorio_rule_puts_the_limit_at_the_margin_over_its_box() -> None:
    q_max, qdot_max, qddot_max = MO_BOX
    L = perturbation_rate_bound(qddot_max, q_max=q_max, qdot_max=qdot_max)
    gm = 1 - measure_family(q_max, qdot_max).beta
    params = make_controller("sta-smc", gains="moreno-osorio").params
    k1, k2 = params.k1[0], params.k2[0]
    assert (k1, k2) == pytest.approx(moreno_osorio_gains(L, gm))
    assert moreno_osorio_rate_limit(k1, k2, gm) == pytest.approx(MO_MARGIN * L)
    assert not moreno_osorio_certificate(k1, k2, 1.01 * MO_MARGIN * L, gm).holds
    # the default stays Levant's; explicit gains win over the rule
    assert make_controller("sta-smc").params.gains == "levant"
    assert make_controller("sta-smc", gains="moreno-osorio", k1=3.0, k2=4.0).params.k1[0] == 3.0
    with pytest.raises(ValueError, match=r"sta-smc\.gains: got 'lqr', expected one of levant"):
        make_controller("sta-smc", gains="lqr")
