"""A real drive and a real encoder in the simulator: delay, quantisation, the rate estimate,
the actuator's lag and rate limit, and carriage friction (afsmc.hardware.sensor,
afsmc.hardware.actuator, afsmc.hardware.friction)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from afsmc.controller import ControllerStep
from afsmc.hardware.actuator import IDEAL_ACTUATOR, Actuator, ActuatorError, actuator_output
from afsmc.hardware.friction import Friction
from afsmc.hardware.sensor import IDEAL_SENSOR, Sensor, SensorError
from afsmc.plants.arm_model import ARM_NOMINAL, acceleration
from afsmc.python_controller import PythonController
from afsmc.registry import make_controller
from afsmc.signals.random_signals import counter_normal
from study.sim.metrics import compute_metrics, total_variation
from study.sim.simulator import SimulationSettings, simulate


def test_rk4_over_a_lagging_actuator_is_fourth_order_in_the_step() -> None:
    """The lag's output is smooth within a sample, so RK4's error falls 16× per halving."""
    lag, p = Actuator(bandwidth=50.0), ARM_NOMINAL.as_array()

    def rhs(time: float, x: np.ndarray) -> np.ndarray:
        v = np.full(2, actuator_output(0.0, 10.0, lag.time_constant, math.inf, time))
        return np.concatenate([x[2:], acceleration(x, v, np.zeros(2), p)])

    errors = []
    for substeps in (1, 2, 4):
        settings = SimulationSettings(T=0.3, Ts=1e-3, substeps=substeps)
        result = simulate(
            OpenLoop(amplitude=0.0, offset=10.0),
            x0=(0.1, 0.2, 0.0, 0.0),
            settings=settings,
            plant_model="arm",
            actuator=lag,
        )
        exact = solve_ivp(
            rhs,
            (0, 0.3),
            [0.1, 0.2, 0.0, 0.0],
            t_eval=result.time,
            rtol=1e-12,
            atol=1e-14,
            method="DOP853",
        )
        errors.append(np.max(np.abs(result.states - exact.y.T)))
    assert errors[0] < 1e-6  # at the studies' Ts = 1 ms, one step a sample: 1e-7 of the state
    assert errors[0] / errors[1] > 12, errors
    assert errors[1] / errors[2] > 12, errors


class OpenLoop(PythonController):
    """u(t) = a (sin 3t, cos 2t) + b, whatever it measures; it records what it measures, so
    the trajectory does not depend on the sensor and the measurement can be compared with
    the true states of the same run."""

    name = "open-loop"

    def __init__(self, amplitude: float = 5.0, offset: float | tuple = 0.0) -> None:
        self.amplitude, self.offset = amplitude, np.asarray(offset, dtype=np.float64)
        self.seen: list[np.ndarray] = []

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        self.seen.append(np.array(x[:4]))
        u = self.amplitude * np.array([math.sin(3 * t), math.cos(2 * t)]) + self.offset
        return ControllerStep(u=u, state=z.copy())


SETTINGS = SimulationSettings(T=0.5, Ts=1e-3)


def _run(sensor: Sensor | None = None, settings: SimulationSettings = SETTINGS, **kwargs):
    controller = OpenLoop(**kwargs)
    result = simulate(
        controller, x0=(0.3, -0.2, 0.5, -0.4), settings=settings, plant_model="arm", sensor=sensor
    )
    assert result.success
    return result, np.array(controller.seen)


@pytest.mark.parametrize("whole", [1, 5, 10])
def test_a_delay_of_k_samples_shifts_the_measurement_by_exactly_k_samples(whole: int) -> None:
    result, seen = _run(Sensor(delay=whole * SETTINGS.Ts))  # 5 × 1 ms is 5.000000000000001
    states = result.states
    np.testing.assert_array_equal(seen[whole:], states[:-whole])
    np.testing.assert_array_equal(seen[:whole], np.repeat(states[:1], whole, axis=0))
    ideal, seen_now = _run()
    np.testing.assert_array_equal(ideal.states, states)  # open loop: the same trajectory
    np.testing.assert_array_equal(seen_now, states)


def test_a_fractional_delay_interpolates_between_the_recorded_samples() -> None:
    result, seen = _run(Sensor(delay=2.25e-3))
    x = result.states
    expected = 0.75 * x[:-2] + 0.25 * np.vstack([x[:1], x[:-3]])
    np.testing.assert_allclose(seen[2:], expected, rtol=0, atol=1e-15)
    assert Sensor(delay=2.25e-3).delay_samples(1e-3) == (2, pytest.approx(0.25))


def test_noise_is_drawn_at_the_sample_the_controller_reads_after_the_delay() -> None:
    noisy = SimulationSettings(T=0.5, Ts=1e-3, noise_q=1e-3, noise_qdot=1e-2, noise_seed=11)
    result, seen = _run(Sensor(delay=3e-3), settings=noisy)
    k = np.arange(len(seen))
    draws = np.array([[counter_normal(11, int(j), i) for i in range(4)] for j in k])
    noise = draws * np.array([1e-3, 1e-3, 1e-2, 1e-2])
    delayed = np.vstack([np.repeat(result.states[:1], 3, axis=0), result.states[:-3]])
    np.testing.assert_allclose(seen - delayed, noise, rtol=1e-12, atol=1e-15)


def test_quantisation_maps_the_angles_to_the_declared_grid() -> None:
    sensor = Sensor(counts=4096)
    result, seen = _run(sensor)
    step = 2 * math.pi / 4096
    assert sensor.quantum == step
    counts = seen[:, :2] / step
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-9)  # on the grid
    assert np.all(np.abs(seen[:, :2] - result.states[:, :2]) <= step / 2 + 1e-15)  # the nearest
    assert len(np.unique(seen[:, 0])) < 0.7 * len(seen)  # many samples share a count
    np.testing.assert_array_equal(seen[:, 2:], result.states[:, 2:])  # the rates measured


@pytest.mark.parametrize("cutoff", [50.0, math.inf])
def test_the_rate_estimate_is_the_filtered_difference_of_the_measured_angles(
    cutoff: float,
) -> None:
    sensor = Sensor(counts=4096, rate="difference", rate_cutoff=cutoff)
    result, seen = _run(sensor)
    alpha = 1.0 if math.isinf(cutoff) else 1.0 - math.exp(-2 * math.pi * cutoff * SETTINGS.Ts)
    assert sensor.filter_gain(SETTINGS.Ts) == pytest.approx(alpha, rel=1e-15)
    angles, estimate = seen[:, :2], np.zeros(2)
    previous = angles[0]
    for k, measured in enumerate(angles):
        estimate = estimate + alpha * ((measured - previous) / SETTINGS.Ts - estimate)
        previous = measured
        np.testing.assert_allclose(seen[k, 2:], estimate, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(seen[0, 2:], [0.0, 0.0])  # it starts at rest, not at the truth
    error = np.abs(seen[100:, 2:] - result.states[100:, 2:])
    assert np.max(error) > 1e-3  # the controller never sees the true rate
    assert np.median(error) < 0.5  # but it is an estimate of it


def test_the_ideal_sensor_and_actuator_give_the_ideal_run_bit_for_bit() -> None:
    controller = make_controller("afsmc")
    noisy = SimulationSettings(T=2.0, noise_q=1e-3, noise_qdot=1e-2, noise_seed=4, u_max=25.0)
    base = simulate(controller, settings=noisy)
    again = simulate(controller, settings=noisy, sensor=IDEAL_SENSOR, actuator=IDEAL_ACTUATOR)
    for name in ("states", "inputs", "sliding", "adaptation"):
        np.testing.assert_array_equal(getattr(again, name), getattr(base, name))
    assert again.applied is None
    assert base.applied is None
    np.testing.assert_array_equal(again.applied_force, base.inputs)


@pytest.mark.parametrize(
    "actuator",
    [Actuator(bandwidth=50.0), Actuator(rate_limit=2000.0), Actuator(50.0, rate_limit=300.0)],
    ids=["lag", "rate-limit", "lag-and-limit"],
)
def test_a_first_order_actuator_follows_its_analytic_step_response(actuator: Actuator) -> None:
    """A held command of 10: v(t) at the samples is the analytic form, and the plant feels
    v(t) (the arm's states equal an accurate integration driven by the analytic v(t))."""
    command = 10.0
    settings = SimulationSettings(T=0.3, Ts=1e-3, substeps=8)  # RK4 converged to 1e-9
    result = simulate(
        OpenLoop(amplitude=0.0, offset=command),
        x0=(0.1, 0.2, 0.0, 0.0),
        settings=settings,
        plant_model="arm",
        actuator=actuator,
    )
    assert result.success
    assert result.applied is not None
    tau = actuator.time_constant
    t = result.time
    if math.isinf(actuator.rate_limit):
        expected = command * (1.0 - np.exp(-t / tau))
    elif tau == 0.0:
        expected = np.minimum(actuator.rate_limit * t, command)
    else:
        knee = (command - actuator.rate_limit * tau) / actuator.rate_limit
        expected = np.where(
            t <= knee,
            actuator.rate_limit * t,
            command - actuator.rate_limit * tau * np.exp(-(t - knee) / tau),
        )
        assert 0.01 < knee < 0.2  # both phases are in the run
    np.testing.assert_allclose(result.applied[:, 0], expected, rtol=0, atol=1e-10)
    np.testing.assert_allclose(result.applied[:, 1], expected, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(result.inputs[:-1], np.full((len(t) - 1, 2), command))
    p = ARM_NOMINAL.as_array()

    def rhs(time: float, x: np.ndarray) -> np.ndarray:
        v = np.full(2, actuator_output(0.0, command, tau, actuator.rate_limit, time))
        return np.concatenate([x[2:], acceleration(x, v, np.zeros(2), p)])

    exact = solve_ivp(
        rhs, (0, t[-1]), [0.1, 0.2, 0.0, 0.0], t_eval=t, rtol=1e-12, atol=1e-14, method="DOP853"
    )
    np.testing.assert_allclose(result.states, exact.y.T, rtol=0, atol=2e-8)
    ideal = simulate(
        OpenLoop(amplitude=0.0, offset=command),
        x0=(0.1, 0.2, 0.0, 0.0),
        settings=settings,
        plant_model="arm",
    )
    assert np.max(np.abs(ideal.states - result.states)) > 1e-4  # the lag is felt


def test_the_chattering_metrics_measure_the_force_the_plant_felt() -> None:
    controller = make_controller("smc")
    settings = SimulationSettings(T=2.0)
    real = simulate(controller, settings=settings, actuator=Actuator(bandwidth=50.0))
    ideal = simulate(controller, settings=settings)
    assert real.success
    assert ideal.success
    assert real.applied is not None
    row = compute_metrics(real, tail_start=1.0)
    assert row["u_tv"] == total_variation(real.applied[:-1])
    assert row["u_tv"] < 0.8 * total_variation(real.inputs[:-1])  # the lag smooths it
    assert compute_metrics(ideal, tail_start=1.0)["u_tv"] == total_variation(ideal.inputs[:-1])


def test_the_actuator_output_is_continuous_and_never_overshoots() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        v0, u = rng.normal(scale=20, size=2)
        tau, rate = rng.uniform(1e-4, 0.02), rng.choice([rng.uniform(10, 5000), math.inf])
        s = np.sort(rng.uniform(0, 0.05, 50))
        v = np.array([actuator_output(v0, u, tau, rate, float(x)) for x in s])
        assert np.all((v - v0) * (u - v0) >= -1e-12)  # towards the command
        assert np.all(np.abs(v - v0) <= np.abs(u - v0) + 1e-12)  # never past it
        slopes = np.diff(np.concatenate([[v0], v])) / np.diff(np.concatenate([[0.0], s]))
        assert np.all(np.abs(slopes) <= min(rate, abs(u - v0) / tau) * (1 + 1e-9))


def test_carriage_friction_opposes_the_carriage_and_slows_it() -> None:
    friction = Friction(carriage_viscous=4.0, carriage_coulomb=1.5, width=0.01, label="carriage")
    rng = np.random.default_rng(5)
    speeds = rng.normal(scale=0.5, size=500)
    force = friction.carriage_force(speeds)
    assert np.all(force * speeds <= 0)
    assert np.all(np.abs(force) <= 4.0 * np.abs(speeds) + 1.5)
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -0.5])  # upright, the carriage moving
    settings = SimulationSettings(T=0.02, Ts=1e-3)
    free = simulate(OpenLoop(amplitude=0.0), x0=x0, settings=settings)
    slowed = simulate(OpenLoop(amplitude=0.0), x0=x0, settings=settings, friction=friction)
    assert free.carriage is not None
    assert slowed.carriage is not None
    lost = slowed.carriage[-1, 2:4] - free.carriage[-1, 2:4]
    assert np.all(np.sign(lost) == -np.sign(x0[6:8]))  # it slows the carriage
    # it is a force in u's channel: at |v| ≫ w its Coulomb part is the constant −c sign(v),
    # and the run is the frictionless run under that constant command, to rounding
    coulomb = Friction(carriage_coulomb=1.5, width=0.01, label="Coulomb")
    rubbed = simulate(OpenLoop(amplitude=0.0), x0=x0, settings=settings, friction=coulomb)
    pushed = simulate(OpenLoop(amplitude=0.0, offset=(-1.5, 1.5)), x0=x0, settings=settings)
    assert rubbed.carriage is not None
    assert pushed.carriage is not None
    assert np.min(np.abs(rubbed.carriage[:, 2:4])) > 40 * coulomb.width  # tanh is ±1 there
    np.testing.assert_allclose(rubbed.carriage, pushed.carriage, rtol=0, atol=1e-14)
    np.testing.assert_allclose(rubbed.states, pushed.states, rtol=0, atol=1e-14)
    assert np.max(np.abs(rubbed.states - free.states)) > 1e-6  # the pendulum feels it too


def test_hardware_the_plant_cannot_have_is_refused_by_field() -> None:
    with pytest.raises(ValueError, match=r"simulate\.friction: .*'arm'.*no carriage"):
        simulate(
            OpenLoop(),
            settings=SETTINGS,
            plant_model="arm",
            friction=Friction(carriage_viscous=1.0, label="carriage"),
        )
    with pytest.raises(SensorError, match=r"^sensor\.delay: got -0\.001"):
        Sensor(delay=-1e-3)
    with pytest.raises(SensorError, match=r"^sensor\.counts: got 4096\.0"):
        Sensor(counts=4096.0)
    with pytest.raises(SensorError, match=r"^sensor\.rate: got 'estimated'"):
        Sensor(rate="estimated")
    with pytest.raises(ActuatorError, match=r"^actuator\.bandwidth: got 0"):
        Actuator(bandwidth=0)
    with pytest.raises(ActuatorError, match=r"^actuator\.rate_limit: got nan"):
        Actuator(rate_limit=math.nan)
