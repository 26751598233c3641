"""python-control interoperability: plant, controllers and closed loop as nlsys."""

from __future__ import annotations

import numpy as np
import pytest
from control import TimeResponseData

from afsmc import plant_iosys
from afsmc.controller import Controller
from afsmc.plant import NOMINAL, acceleration
from afsmc.registry import make_controller
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.reference import PAPER_REFERENCE
from study.sim.interop import (
    CONTROL_NAMES,
    STATE_NAMES,
    closed_loop_nlsys,
    closed_loop_response,
    controller_nlsys,
    plant_nlsys,
)
from study.sim.result import SimulationResult
from study.sim.simulator import SimulationSettings, simulate

X0 = (0.2, 0.2, 0.0, 0.0)
X = np.array([0.15, -0.1, 0.4, -0.3])
X8 = np.r_[X, 0.3, -0.2, 0.5, 0.1]  # the measured state: angles, rates, carriage


def test_plant_nlsys_is_the_plant() -> None:
    u = np.array([1.5, -0.7])
    sys = plant_nlsys(NOMINAL.scaled(m1=2))
    assert sys.input_labels == list(CONTROL_NAMES)
    assert sys.output_labels == list(STATE_NAMES)
    qdd = acceleration(X, u, np.zeros(2), NOMINAL.scaled(m1=2).as_array())
    np.testing.assert_allclose(sys._rhs(0.0, X, u), np.r_[X[2:4], qdd], rtol=1e-14)


def test_plant_nlsys_disturbances() -> None:
    u, d = np.array([1.5, -0.7]), np.array([0.2, -0.1])
    expected = np.r_[X[2:4], acceleration(X, u, 2 * d, NOMINAL.as_array())]
    sys = plant_nlsys(disturbance=Disturbance("constant", amplitude=d), disturbance_inputs=True)
    assert sys.input_labels == ["u1", "u2", "d1", "d2"]
    np.testing.assert_allclose(sys._rhs(0.3, X, np.r_[u, d]), expected, rtol=1e-14)


def test_the_plant_system_lives_beside_the_plant() -> None:
    # one plant_nlsys, in afsmc.plant_iosys; study.sim.interop re-exports it
    assert plant_nlsys is plant_iosys.plant_nlsys
    u = np.array([1.5, -0.7])
    bare = plant_iosys.plant_nlsys(NOMINAL, carriage=True)
    assert bare.state_labels == list(plant_iosys.FULL_STATE_NAMES)
    constant = Disturbance("constant", amplitude=(0.2, -0.1))

    def torque(t: float, d: np.ndarray) -> None:
        d[:] = (0.2, -0.1)

    # a study disturbance and the same torque handed in as a function give the same system
    np.testing.assert_array_equal(
        plant_iosys.plant_nlsys(NOMINAL, torque)._rhs(0.3, X, u),
        plant_iosys.plant_nlsys(NOMINAL, constant)._rhs(0.3, X, u),
    )
    assert not np.array_equal(
        plant_iosys.plant_nlsys(NOMINAL, torque)._rhs(0.3, X, u), bare._rhs(0.3, X8, u)[0:4]
    )


@pytest.mark.parametrize(
    ("name", "overrides"),
    [("afsmc", {}), ("smc", {"integral_surface": True}), ("lqr", {}), ("fsmc", {})],
)
def test_controller_nlsys_reads_the_kernel(name: str, overrides: dict) -> None:
    ctrl = make_controller(name, **overrides)
    sys = controller_nlsys(ctrl, dt_adapt=1e-3)
    t, r = 0.4, PAPER_REFERENCE(0.4)
    z = ctrl.initial_state(X8)
    step = ctrl.step(t, 1e-3, X8, r, z)
    np.testing.assert_array_equal(sys._out(t, z, np.r_[X8, r]), step.u)
    np.testing.assert_allclose(sys._rhs(t, z, np.r_[X8, r]), (step.state - z) / 1e-3, atol=1e-12)
    if name == "smc":  # z = ∫e, so ż = e exactly
        np.testing.assert_allclose(sys._rhs(t, z, np.r_[X8, r]), r[0:2] - X[0:2], rtol=1e-12)
    if name == "afsmc":  # θ̇_i = −γ_i s_i ξ (eq. 24): nonzero
        assert np.abs(sys._rhs(t, z, np.r_[X8, r])[2:]).max() > 0


def test_closed_loop_signals() -> None:
    sys = closed_loop_nlsys(make_controller("lqr"))
    assert sys.ninputs == 0
    assert sys.output_labels == list(STATE_NAMES + CONTROL_NAMES)
    assert sys.nstates == 8  # the plant with its carriage (LQR has no state of its own)
    with pytest.raises(ValueError, match="x0"):
        closed_loop_response(make_controller("lqr"), NOMINAL, (0.2, 0.2), 1.0)


def _gap(
    name: str, T: float, Ts: float, n_points: int
) -> tuple[np.ndarray, TimeResponseData, SimulationResult]:
    ctrl = make_controller(name)
    response = closed_loop_response(ctrl, NOMINAL, X0, T, n_points=n_points)
    sampled = simulate(ctrl, NOMINAL, X0, settings=SimulationSettings(T=T, Ts=Ts))
    stride = round((T / (n_points - 1)) / Ts)
    x_cont = response.states[-8:].T
    sampled_x = np.column_stack([sampled.states, sampled.carriage])[::stride]
    gap = np.abs(x_cont[:, 0:4] - sampled_x[:, 0:4]).max(axis=0)
    # the carriage integrates the same accelerations twice: it agrees too (to O(Ts) m)
    assert np.abs(x_cont[:, 4:] - sampled_x[:, 4:]).max() < 0.05 * max(
        1.0, np.abs(sampled_x[:, 4:]).max()
    )
    return gap, response, sampled


def test_lqr_closed_loop_matches_the_simulator() -> None:
    # Continuous loop (RK45, rtol 1e-6) vs the 1 ms zero-order-hold loop over 5 s; measured
    # max gap (4.1e-4, 2.8e-4) rad and (4.7e-3, 3.2e-3) rad/s. Tolerances 1e-3 rad, 1e-2 rad/s.
    gap, response, _ = _gap("lqr", 5.0, 1e-3, 501)
    assert np.all(gap[0:2] < 1e-3)
    assert np.all(gap[2:4] < 1e-2)
    assert np.all(np.isfinite(response.outputs))
    # the gap is the hold: at Ts = 0.1 ms it shrinks tenfold (measured 0.100×)
    fine, _, _ = _gap("lqr", 5.0, 1e-4, 501)
    assert np.all(fine < 0.2 * gap)


def _replayed_state(ctrl: Controller, sampled: SimulationResult) -> np.ndarray:
    """The simulator's controller state at the end, rebuilt by replaying its kernel calls."""
    z = ctrl.initial_state(sampled.states[0]).copy()
    u, diag = np.zeros(2), np.zeros(4)
    for k in range(len(sampled.time) - 1):
        x = np.r_[sampled.states[k], sampled.carriage[k]]
        r = sampled.reference[k].copy()
        ctrl.kernel(sampled.time[k], 1e-3, x, r, z, ctrl.parameters(), u, diag)
        assert u.tobytes() == sampled.inputs[k].tobytes()  # it is the simulator's run
    return z


def test_afsmc_closed_loop_matches_the_simulator() -> None:
    # 3,756 states (∫e, θ, w, x) over 2 s; measured max gap (2.1e-5, 5.2e-5) rad and
    # (1.8e-3, 4.2e-3) rad/s, and the adaptive parameters θ, w differ by 1.5e-3 of how far
    # they moved. Tolerances: 5e-4 rad, 2e-2 rad/s, 1e-2 (the switching terms sgn s and the
    # blend are evaluated continuously on one side and held for 1 ms on the other).
    ctrl = make_controller("afsmc")
    gap, response, sampled = _gap("afsmc", 2.0, 1e-3, 201)
    assert response.states.shape == (3760, 201)
    assert np.all(gap[0:2] < 5e-4)
    assert np.all(gap[2:4] < 2e-2)
    z0 = ctrl.initial_state(np.asarray(X0))
    z_sampled = _replayed_state(ctrl, sampled)
    z_cont = response.states[:-8, -1]
    moved = np.linalg.norm(z_sampled[2:] - z0[2:])
    assert moved > 0
    assert np.linalg.norm(z_cont[2:] - z_sampled[2:]) < 1e-2 * moved
    np.testing.assert_allclose(z_cont[0:2], z_sampled[0:2], rtol=1e-2)  # ∫e


@pytest.mark.parametrize("model", ["paper", "rigid"])
def test_plant_nlsys_with_the_carriage_is_the_simulators_plant(model: str) -> None:
    from afsmc.plant_models import model_code, state_acceleration_of

    u = np.array([1.5, -0.7])
    sys = plant_nlsys(NOMINAL, model=model, carriage=True)
    assert sys.state_labels == ["q1", "q2", "q1_dot", "q2_dot", "xc", "yc", "xc_dot", "yc_dot"]
    a = state_acceleration_of(model_code("test", model), *X, *u, 0.0, 0.0, NOMINAL.as_array())
    np.testing.assert_allclose(
        sys._rhs(0.0, X8, u), np.r_[X8[2:4], a[0:2], X8[6:8], a[2:4]], rtol=1e-14
    )
    if model == "rigid":  # a different plant away from the upright
        paper = plant_nlsys(NOMINAL)._rhs(0.0, X, u)
        assert np.abs(sys._rhs(0.0, X8, u)[2:4] - paper[2:4]).max() > 1e-3
