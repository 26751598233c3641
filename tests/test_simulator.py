"""The sampled-data simulator: accuracy, determinism, failures as results, bad input."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from afsmc import make_controller
from afsmc.controller import Controller
from afsmc.plant import NOMINAL
from afsmc.plant_models import centre_of_mass_of, model_code
from study import Disturbance, SimulationSettings, simulate
from study.sim.metrics import compute_metrics


@numba.njit
def _constant_kernel(t, dt, x, r, z, p, u, diag):
    u[0] = p[0]
    u[1] = p[0]
    diag[:] = 0.0
    return int(p[1])


class _Constant(Controller):
    """A test controller: constant force p[0] and status p[1] (never mind the state)."""

    name = "constant"

    def __init__(self, force: float, status: int = 0) -> None:
        self._p = np.array([force, float(status)])

    @property
    def kernel(self):
        return _constant_kernel

    def parameters(self) -> np.ndarray:
        return self._p

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(1)


def _tail_rms(**settings) -> np.ndarray:
    result = simulate(make_controller("afsmc"), settings=SimulationSettings(**settings))
    metrics = compute_metrics(result, tail_start=10.0)
    return np.array([metrics["rms_tail_q1"], metrics["rms_tail_q2"]])


def test_halving_the_sample_time_and_the_rk4_step_changes_the_tail_rms_by_under_5_percent():
    coarse = _tail_rms(Ts=1e-3)
    fine = _tail_rms(Ts=5e-4)
    assert np.all(np.abs(fine - coarse) / coarse < 0.05), (coarse, fine)


def test_halving_only_the_rk4_step_changes_almost_nothing():
    coarse = _tail_rms(Ts=1e-3, substeps=1)
    fine = _tail_rms(Ts=1e-3, substeps=2)
    np.testing.assert_allclose(fine, coarse, rtol=1e-4)


def test_the_same_inputs_give_bit_identical_output():
    kwargs = dict(
        x0=(0.1, -0.2, 0.0, 0.1),
        settings=SimulationSettings(T=3.0, noise_q=1e-3, noise_seed=5),
        disturbance=Disturbance(kind="noise", amplitude=0.1, cutoff=5.0, seed=3),
    )
    a = simulate(make_controller("afsmc"), **kwargs)
    b = simulate(make_controller("afsmc"), **kwargs)
    for name in ("states", "inputs", "sliding", "adaptation", "disturbance"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_falling_pendulum_is_a_result_not_an_exception():
    result = simulate(_Constant(0.0), x0=(0.3, 0.0, 0.0, 0.0), settings=SimulationSettings(T=5))
    assert not result.success
    assert result.cause.startswith("pendulum angle beyond")
    assert 0.2 < result.t_fail < 5.0
    assert abs(result.states[-1, 0]) > math.pi / 2
    assert "t = " in result.message
    assert len(result.time) == len(result.inputs) == round(result.t_fail / 1e-3) + 1
    metrics = compute_metrics(result)
    assert metrics["success"] is False
    assert math.isnan(metrics["rms_tail_q1"])


@pytest.mark.parametrize(
    ("controller", "cause"),
    [
        (_Constant(float("nan")), "non-finite control"),
        (_Constant(0.0, status=1), "controller gain estimate singular"),
    ],
)
def test_controller_failures_end_the_run_with_their_cause(controller, cause):
    result = simulate(controller, settings=SimulationSettings(T=1.0))
    assert not result.success
    assert result.cause == cause
    assert result.t_fail == 0.0


def test_actuator_saturation_is_applied():
    result = simulate(make_controller("afsmc"), settings=SimulationSettings(T=1.0, u_max=2.0))
    assert np.abs(result.inputs).max() == pytest.approx(2.0)


def test_result_to_pandas_has_one_row_per_sample():
    result = simulate(make_controller("afsmc"), settings=SimulationSettings(T=0.5))
    frame = result.to_pandas()
    assert len(frame) == 501
    assert {
        "time",
        "q1",
        "qd1",
        "e1",
        "u1",
        "s1",
        "theta_drift",
        "xc",
        "yc",
        "xc_dot",
        "yc_dot",
    } <= set(frame.columns)
    np.testing.assert_array_equal(frame["xc_dot"], result.carriage[:, 2])
    np.testing.assert_allclose(frame["e1"], frame["qd1"] - frame["q1"])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"Ts": 0.0}, "Ts"),
        ({"T": -1.0}, "T"),
        ({"substeps": 0}, "substeps"),
        ({"u_max": -5.0}, "u_max"),
        ({"Ts": 30.0}, "Ts"),
        ({"noise_q": -1.0}, "noise_q"),
        ({"track_limit": 0.0}, "track_limit"),
    ],
)
def test_bad_settings_are_named(kwargs, field):
    with pytest.raises(ValueError, match=rf"simulation\.{field}: got"):
        SimulationSettings(**kwargs)


def test_bad_initial_state_is_named():
    with pytest.raises(ValueError, match="x0"):
        simulate(make_controller("afsmc"), x0=(0.2, 0.2))


def test_integer_noise_settings_run():
    """``noise_q = 0`` in a TOML config arrives as an int; the compiled loop needs floats."""
    settings = SimulationSettings(T=0.2, noise_q=0, noise_qdot=0)
    as_float = SimulationSettings(T=0.2, noise_q=0.0, noise_qdot=0.0)
    a = simulate(make_controller("lqr"), settings=settings)
    b = simulate(make_controller("lqr"), settings=as_float)
    assert a.success
    np.testing.assert_array_equal(a.states, b.states)
    noisy = simulate(
        make_controller("lqr"), settings=SimulationSettings(T=0.2, noise_q=1, noise_seed=2)
    )
    assert not np.array_equal(noisy.inputs, a.inputs)


@pytest.mark.parametrize("plant_model", ["paper", "rigid"])
def test_the_carriage_obeys_momentum_conservation(plant_model):
    """Free system from rest (u = 0): the horizontal centre of mass of carriage + pendulum
    stays put, (m0 + m1) xc + m1 X = const, while the pendulum swings and the carriage moves."""
    kind = model_code("test", plant_model)
    p = NOMINAL.as_array()
    result = simulate(
        _Constant(0.0),
        x0=(0.3, -0.2, 0.0, 0.0),
        plant_model=plant_model,
        settings=SimulationSettings(T=0.4, Ts=1e-4),
    )
    assert result.success
    com = np.array([centre_of_mass_of(kind, q1, q2, p)[:2] for q1, q2 in result.states[:, :2]])
    total = NOMINAL.m0 + NOMINAL.m1
    centre = total * result.carriage[:, 0:2] + NOMINAL.m1 * com
    moved = np.abs(result.carriage[:, 0:2] - result.carriage[0, 0:2]).max()
    assert moved > 0.02
    assert np.abs(centre - centre[0]).max() < 1e-9 * moved


@pytest.mark.parametrize("plant_model", ["paper", "rigid"])
def test_a_constant_force_accelerates_the_whole_system(plant_model):
    """u = F on both axes from the upright: the system's centre of mass accelerates at
    F / (m0 + m1), so (m0 + m1) xc + m1 (X − X0) = F t² / 2 whatever the pendulum does."""
    kind = model_code("test", plant_model)
    p = NOMINAL.as_array()
    result = simulate(
        _Constant(0.5),
        x0=(0.05, 0.0, 0.0, 0.0),
        plant_model=plant_model,
        settings=SimulationSettings(T=0.5, Ts=1e-4),
    )
    assert result.success
    com = np.array([centre_of_mass_of(kind, q1, q2, p)[:2] for q1, q2 in result.states[:, :2]])
    total = NOMINAL.m0 + NOMINAL.m1
    centre = total * result.carriage[:, 0:2] + NOMINAL.m1 * (com - com[0])
    expected = 0.5 * result.time**2 / 2
    np.testing.assert_allclose(centre[:, 0], expected, atol=1e-10)
    np.testing.assert_allclose(centre[:, 1], expected, atol=1e-10)


def test_leaving_the_track_is_a_failure_with_its_own_cause():
    result = simulate(
        _Constant(3.0),
        x0=(0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0),
        settings=SimulationSettings(T=10.0, track_limit=0.25),
    )
    assert not result.success
    assert result.cause == "carriage beyond the track limit"
    # the carriage starts at xc = 0.5: the limit is measured from the start
    assert abs(result.carriage[-1, 0] - 0.5) > 0.25
    assert abs(result.carriage[-2, 0] - 0.5) <= 0.25
    metrics = compute_metrics(result)
    assert metrics["carriage_travel"] > 0.25


def test_the_rigid_plant_is_a_different_plant_with_the_same_upright():
    settings = SimulationSettings(T=5.0)
    paper = simulate(make_controller("lqr"), settings=settings)
    rigid = simulate(make_controller("lqr"), settings=settings, plant_model="rigid")
    assert rigid.success
    assert rigid.meta["plant_model"] == "rigid"
    gap = np.abs(rigid.states - paper.states).max()
    assert 1e-5 < gap < 0.05
    with pytest.raises(ValueError, match="plant_model"):
        simulate(make_controller("lqr"), plant_model="flexible")


@pytest.mark.parametrize("substeps", [1, 3])
def test_a_tabled_noise_disturbance_is_bit_identical_to_evaluating_it(monkeypatch, substeps):
    """The noise's stage values are computed once per grid and reused: same run, bit for bit."""
    from study.sim import simulator

    noise = Disturbance(kind="noise", amplitude=(0.05, 0.05), cutoff=10.0, seed=3)
    settings = SimulationSettings(T=0.5, Ts=1e-3, substeps=substeps)
    controller = make_controller("lqr")
    assert simulator._disturbance_table(noise, settings).shape == (501, substeps, 6)
    tabled = simulate(
        controller, NOMINAL, (0.2, -0.1, 0.0, 0.0), settings=settings, disturbance=noise
    )
    monkeypatch.setattr(simulator, "_TABLE_LIMIT", 0)  # evaluate d inside the loop instead
    assert simulator._disturbance_table(noise, settings).shape[0] == 0
    direct = simulate(
        controller, NOMINAL, (0.2, -0.1, 0.0, 0.0), settings=settings, disturbance=noise
    )
    np.testing.assert_array_equal(tabled.states, direct.states)
    np.testing.assert_array_equal(tabled.disturbance, direct.disturbance)
    np.testing.assert_array_equal(tabled.inputs, direct.inputs)
    assert np.abs(tabled.disturbance).max() > 0.01  # the noise is really there
    # another seed is another table, not the cached one
    other = Disturbance(kind="noise", amplitude=(0.05, 0.05), cutoff=10.0, seed=4)
    monkeypatch.setattr(simulator, "_TABLE_LIMIT", 250_000)
    assert not np.array_equal(
        simulator._disturbance_table(other, settings), simulator._disturbance_table(noise, settings)
    )


def test_the_reference_is_evaluated_once_per_grid_and_shared_read_only(monkeypatch):
    """Every sample's reference comes from one table per grid: the same bits as evaluating it
    at t_k = k Ts, shared by the runs (read-only views), and the loop without the table (a
    grid longer than the table limit) computes the same run."""
    from afsmc.signals.reference import PAPER_REFERENCE
    from study.sim import simulator

    settings = SimulationSettings(T=0.5)
    first = simulate(make_controller("lqr"), settings=settings)
    second = simulate(make_controller("smc"), settings=settings)
    assert np.shares_memory(first.reference, second.reference)
    assert not first.reference.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        first.reference[0, 0] = 1.0
    for k in (0, 1, 250, 500):
        assert first.reference[k].tobytes() == PAPER_REFERENCE(k * 1e-3).tobytes()
    monkeypatch.setattr(simulator, "_TABLE_LIMIT", 0)
    direct = simulate(make_controller("lqr"), settings=settings)
    assert not np.shares_memory(direct.reference, first.reference)
    np.testing.assert_array_equal(direct.reference, first.reference)
    np.testing.assert_array_equal(direct.states, first.states)


def test_tabled_measurement_noise_is_bit_identical_to_drawing_it(monkeypatch):
    """The noise's normals are drawn once per seed and grid; the loop's own draws (past the
    table limit) give the same run; another seed gives other numbers."""
    from study.sim import simulator

    settings = SimulationSettings(T=0.5, noise_q=1e-3, noise_qdot=1e-2, noise_seed=11)
    controller = make_controller("afsmc")
    levels = np.array([1e-3, 1e-3, 1e-2, 1e-2, 0, 0, 0, 0])
    assert simulator._noise_samples(settings, levels).shape == (501, 4)
    assert simulator._noise_samples(settings, np.zeros(8)).shape[0] == 0
    tabled = simulate(controller, settings=settings)
    quiet = simulate(controller, settings=SimulationSettings(T=0.5))
    monkeypatch.setattr(simulator, "_TABLE_LIMIT", 0)
    assert simulator._noise_samples(settings, levels).shape[0] == 0
    drawn = simulate(controller, settings=settings)
    np.testing.assert_array_equal(tabled.states, drawn.states)
    np.testing.assert_array_equal(tabled.inputs, drawn.inputs)
    assert np.abs(tabled.inputs - quiet.inputs).max() > 1e-3  # the noise is really there
    monkeypatch.setattr(simulator, "_TABLE_LIMIT", 250_000)
    other = SimulationSettings(T=0.5, noise_q=1e-3, noise_qdot=1e-2, noise_seed=12)
    assert not np.array_equal(
        simulator._noise_samples(other, levels), simulator._noise_samples(settings, levels)
    )
