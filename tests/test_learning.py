"""Replaying the AFSMC kernel over a recorded run (reports.learning)."""

from __future__ import annotations

import numpy as np
import pytest

from afsmc.adaptive import make_afsmc
from afsmc.plant import NOMINAL, drift_and_gain
from reports.learning import replay, xi_norm2


def test_replay_reproduces_the_simulation_exactly():
    r = replay(make_afsmc(adaptation_scale=1e4), T=1.0, every=1)
    assert r.success
    assert r.max_replay_error == 0.0
    # at t = 0, θ = θ0 = 0 and w = w0 = G(0) of the nominal model: f̂ = 0, Ĝ = G(0)
    _, G0 = drift_and_gain(np.zeros(4), NOMINAL.as_array())
    assert np.all(r.f_hat[0] == 0.0)
    assert r.G_hat[0] == pytest.approx(G0)
    assert np.abs(r.f_hat).max() > 0.0  # adaptation moved θ


def test_membership_width_reaches_the_grid():
    wide, narrow = make_afsmc(), make_afsmc(membership_width=0.1)
    assert narrow.grid.width == 0.1
    # wide sets: ξ nearly uniform over 625 rules, ‖ξ‖² ≈ 1/625
    assert xi_norm2(wide) == pytest.approx(1 / 625, rel=0.2)
    assert xi_norm2(narrow) > 10 * xi_norm2(wide)
