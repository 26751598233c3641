"""The matched switching gain of smc-matched: its sliding condition holds over the family."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc.plant import NOMINAL, drift_and_gain, mass_matrix
from afsmc.registry import make_controller
from baselines.matched_gain import (
    DEFAULT_DISTURBANCE,
    MASS_RANGE,
    UncertaintyBounds,
    derive_matched_gain,
)
from study.config.study_config import load_config


def _worst_reaching_margin(K: float, n: int = 4000, seed: int = 3) -> float:
    """max_i,sample of s_i ṡ_i + η |s_i| for eq. 15 on random plants, states and disturbances.

    Samples states in the box |q| ≤ 0.6, |q̇| ≤ 1, masses m1 × U(0.5, 2), torques with
    |d_i| ≤ 2 N·m (half of them at the vertices), references within the bounds and the signs
    of s (|s_i| = 1, so the value is ṡ_i sgn s_i + η). ≤ 0 means the condition holds.
    """
    b = UncertaintyBounds()
    rng = np.random.default_rng(seed)
    nominal = NOMINAL.as_array()
    worst = -np.inf
    for k in range(n):
        x = np.concatenate(
            [rng.uniform(-b.q_max, b.q_max, 2), rng.uniform(-b.qdot_max, b.qdot_max, 2)]
        )
        plant = NOMINAL.scaled(m1=rng.uniform(*MASS_RANGE)).as_array()
        d = (rng.choice([-1.0, 1.0], 2) if k % 2 else rng.uniform(-1, 1, 2)) * b.d_torque
        yd_dot = rng.uniform(-b.yd_dot_max, b.yd_dot_max, 2)
        yd_ddot = rng.uniform(-b.yd_ddot_max, b.yd_ddot_max, 2)
        sign = rng.choice([-1.0, 1.0], 2)
        rho = b.alpha1 * (yd_dot - x[2:4])
        f_hat, G_hat = drift_and_gain(x, nominal)
        u = np.linalg.solve(G_hat, yd_ddot + rho - f_hat + K * sign)  # eq. 15
        f, G = drift_and_gain(x, plant)
        s_dot = yd_ddot + rho - f - G @ u - np.linalg.solve(mass_matrix(x[:2], plant), d)
        worst = max(worst, float(np.max(sign * s_dot + b.eta)))
    return worst


def test_derived_gain_satisfies_the_sliding_condition_over_the_family() -> None:
    gain = derive_matched_gain()
    assert gain.family.delta > 0.5  # the diagonal-dominance assumption holds with room
    assert gain.family.f_abs <= 16.0
    assert gain.family.g_abs <= 1.9
    assert _worst_reaching_margin(gain.K) <= 0.0


def test_paper_gain_breaks_the_sliding_condition() -> None:
    assert _worst_reaching_margin(1.0) > 0.0


def test_gain_grows_with_the_disturbance_bound() -> None:
    small = derive_matched_gain(UncertaintyBounds(d_torque=0.2)).K
    large = derive_matched_gain().K
    assert small < large
    assert large - small == pytest.approx(
        (derive_matched_gain().d_max * 0.9) / derive_matched_gain().family.delta
    )


def test_default_disturbance_is_the_default_studys_largest() -> None:
    config = load_config("default")
    assert config.axes is not None
    amplitudes = []
    for entry in config.axes.disturbance:
        spec = dict(entry.spec)
        scale = 4.0 if spec.get("kind") == "noise" else 1.0  # 4 σ of the band-limited noise
        amplitudes.append(scale * float(np.max(np.abs(spec.get("amplitude", 0.0)))))
    assert max(amplitudes) == DEFAULT_DISTURBANCE


def test_factories_use_the_derived_gain_and_keep_the_paper_variants() -> None:
    gain = derive_matched_gain()
    sign = make_controller("smc-matched").describe()
    layer = make_controller("smc-matched-boundary").describe()
    assert sign["K"] == (gain.K, gain.K)
    assert sign["boundary"] == (0.0, 0.0)
    assert layer["boundary"] == (gain.boundary(), gain.boundary())
    assert gain.layer_loop_gain(boundary=gain.boundary()) == pytest.approx(0.5)
    assert make_controller("smc").describe()["K"] == (1.0, 1.0)
    assert make_controller("smc-matched", K=3.0).describe()["K"] == (3.0, 3.0)
    with pytest.raises(TypeError, match="d_max"):
        make_controller("smc-matched", d_max=1.0)
    with pytest.raises(ValueError, match="eta"):
        make_controller("smc-matched", eta=-1.0)


def test_the_afsmcs_information_gives_twice_its_drift_bound_plus_eta() -> None:
    """information = "afsmc": no disturbance bound, M = G Ĝ⁻¹ taken as I, so (*) is
    K = 2 |f|max + η, and nothing depends on the measured family."""
    gain = derive_matched_gain(UncertaintyBounds(information="afsmc", d_torque=0.0))
    assert pytest.approx(2 * 16.0 + 1.0) == gain.K
    assert gain.d_max == 0.0
    assert make_controller("smc-matched", information="afsmc").params.K == (33.0, 33.0)
    wider = make_controller("smc-matched", information="afsmc", f_max=20.0)
    assert wider.params.K == (41.0, 41.0)


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"information": "oracle"}, r"information: got 'oracle', expected one of"),
        ({"information": "afsmc", "d_torque": 1.0}, r"d_torque: got 1\.0 with information"),
    ],
)
def test_bad_information_is_refused(overrides: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_controller("smc-matched-boundary", **overrides)
