"""Joint friction (afsmc.hardware.friction) as physics in the simulator, and as a study axis."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from afsmc.controller import Controller, ControllerStep
from afsmc.hardware.friction import NO_FRICTION, Friction, FrictionError, friction_torque
from afsmc.plant import NOMINAL
from afsmc.plant_models import PLANT_MODELS
from afsmc.plants.arm import ARM
from afsmc.plants.arm_model import ARM_NOMINAL, kinetic_energy
from afsmc.python_controller import PythonController
from afsmc.registry import make_controller
from study.config.study_config import parse_config
from study.config.validation import ConfigError
from study.design.scenarios import _canonical, expand_runs
from study.sim.simulator import (
    SimulationSettings,
    _reference_samples,
    _rk4,
    plant_reference,
    resolve_plant,
    simulate,
)

JOINTS = Friction(viscous=(2.0, 0.6), coulomb=(5.0, 2.0), width=0.01, label="joint friction")
"""The arm study's joint friction (study/configs/arm.toml)."""


class Zero(PythonController):
    """u = 0: the plant left to itself."""

    name = "zero"

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.zeros(2), state=z.copy())


def _random_frictions(rng: np.random.Generator, n: int) -> list[Friction]:
    return [
        Friction(rng.uniform(0, 5, 2), rng.uniform(0, 10, 2), rng.uniform(1e-3, 1.0))
        for _ in range(n)
    ]


def test_the_force_opposes_the_motion_and_is_bounded_at_random_rates() -> None:
    rng = np.random.default_rng(7)
    for friction in _random_frictions(rng, 50):
        rates = rng.normal(scale=rng.choice([1e-3, 0.1, 10.0]), size=(400, 2))
        tau = friction.torque(rates)
        b, c = np.array(friction.viscous), np.array(friction.coulomb)
        assert np.all(tau * rates <= 0.0)
        assert np.all(np.abs(tau) <= b * np.abs(rates) + c + 1e-12)
        compiled = [
            [
                friction_torque(q, friction.viscous[i], friction.coulomb[i], friction.width)
                for i, q in enumerate(row)
            ]
            for row in rates[:20]
        ]
        np.testing.assert_allclose(compiled, tau[:20], rtol=1e-14, atol=0)  # as compiled


def test_the_coulomb_part_tends_to_minus_c_sign_of_the_rate() -> None:
    friction = Friction(coulomb=(5.0, 2.0), width=0.01)
    c = np.array(friction.coulomb)
    for factor in (3.0, 30.0, 1e4):
        rates = np.array([[factor, -factor], [-factor, factor]]) * friction.width
        gap = np.abs(friction.torque(rates) + c * np.sign(rates))
        assert np.all(gap <= c * (1.0 - math.tanh(factor)) + 1e-15), (factor, gap)
    assert np.all(gap == 0.0)  # |q̇| = 10⁴ w: tanh is 1 in double precision
    slow = np.array([1e-4, -1e-4])  # |q̇| ≪ w: a steep viscous slope c / w instead of sticking
    np.testing.assert_allclose(friction.torque(slow), -c * slow / friction.width, rtol=1e-4)


def test_the_arm_loses_to_friction_exactly_the_work_friction_does() -> None:
    """u = 0, d = 0, a horizontal arm moving: ΔKE = ∫ q̇ᵀ τ_f dt < 0 (energy balance)."""
    friction = Friction(viscous=(2.0, 0.6), coulomb=(5.0, 2.0), width=0.2)
    settings = SimulationSettings(T=1.0, Ts=1e-3, substeps=4)
    x0 = (0.0, 0.0, 1.0, -1.5)
    result = simulate(Zero(), x0=x0, settings=settings, plant_model="arm", friction=friction)
    assert result.success
    p = ARM_NOMINAL.as_array()
    energy = np.array([kinetic_energy(np.ascontiguousarray(x), p) for x in result.states])
    rates = result.states[:, 2:4]
    power = np.sum(rates * friction.torque(rates), axis=1)
    work = float(np.sum(0.5 * (power[1:] + power[:-1])) * settings.Ts)
    change = float(energy[-1] - energy[0])
    assert change < -0.5 * energy[0]  # friction takes most of the energy in a second
    # the trapezoid on 1 ms samples is the error: O(Ts²) of the power's curvature
    assert abs(change - work) <= 1e-4 * abs(work), (change, work)
    free = simulate(Zero(), x0=x0, settings=settings, plant_model="arm")
    free_energy = [kinetic_energy(np.ascontiguousarray(x), p) for x in free.states]
    assert np.ptp(free_energy) < 1e-9 * free_energy[0]  # without friction it keeps its energy


def _frictionless_loop(name: str, plant: str, packed: np.ndarray, x0: tuple, T: float) -> tuple:
    """The sampled loop without the simulator: the controller's kernel, then the plant's
    frictionless RK4 (:func:`study.sim.simulator._rk4`); the states and inputs it records."""
    controller = _controller(name, plant)
    settings = SimulationSettings(T=T, Ts=1e-3)
    reference = simulate(controller, packed, x0, settings=settings, plant_model=plant)
    table = _reference_samples(plant_reference(resolve_plant(plant)), settings)
    x = np.zeros(8)
    x[:4] = x0
    z = np.ascontiguousarray(controller.initial_state(x.copy()), dtype=np.float64)
    p = controller.parameters()
    u, diag, d_p = np.zeros(2), np.zeros(4), np.zeros(8)
    kind = PLANT_MODELS[plant]
    states, inputs = [], []
    for k in range(settings.n_steps + 1):
        states.append(x[:4].copy())
        controller.kernel(k * settings.Ts, settings.Ts, x.copy(), table[k].copy(), z, p, u, diag)
        inputs.append(u.copy())
        if k < settings.n_steps:
            _rk4(x, u, k * settings.Ts, settings.Ts, packed, kind, 0, d_p)
    return reference, np.array(states), np.array(inputs)


def _controller(name: str, plant: str) -> Controller:
    return make_controller(name, **({"nominal_model": plant} if name == "afsmc" else {}))


@pytest.mark.parametrize(
    ("name", "plant", "packed", "x0"),
    [
        ("afsmc", "paper", NOMINAL.as_array(), (0.2, 0.2, 0.0, 0.0)),
        ("ctc-arm", "arm", ARM_NOMINAL.as_array(), (0.3, -0.3, 0.0, 0.0)),
    ],
)
def test_no_friction_gives_the_frictionless_states_bit_for_bit(
    name: str, plant: str, packed: np.ndarray, x0: tuple
) -> None:
    reference, states, inputs = _frictionless_loop(name, plant, packed, x0, T=2.0)
    assert reference.success
    np.testing.assert_array_equal(reference.states, states)
    np.testing.assert_array_equal(reference.inputs, inputs)
    controller = _controller(name, plant)
    settings = SimulationSettings(T=2.0, Ts=1e-3)
    for zero in (NO_FRICTION, Friction(label="zero")):
        again = simulate(
            controller, packed, x0, settings=settings, plant_model=plant, friction=zero
        )
        np.testing.assert_array_equal(again.states, states)
    rubbed = simulate(controller, packed, x0, settings=settings, plant_model=plant, friction=JOINTS)
    assert not np.array_equal(rubbed.states, states)  # and friction does change the run


def test_a_plugin_plant_sees_the_friction() -> None:
    """The arm integrated through its compiled derivative (a plugin's path) feels friction as
    the inlined arm does."""
    plugin = dataclasses.replace(ARM, name="arm-plugin", model_code=None)
    controller = make_controller("ctc-arm")
    settings = SimulationSettings(T=2.0, Ts=1e-3)
    x0 = (0.3, -0.3, 0.0, 0.0)
    inlined = simulate(controller, x0=x0, settings=settings, plant_model="arm", friction=JOINTS)
    through = simulate(controller, x0=x0, settings=settings, plant_model=plugin, friction=JOINTS)
    free = simulate(controller, x0=x0, settings=settings, plant_model=plugin)
    np.testing.assert_allclose(through.states, inlined.states, rtol=0, atol=1e-12)
    assert np.max(np.abs(through.states - free.states)) > 1e-4


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"viscous": -1}, "viscous"),
        ({"viscous": [1.0, 2.0, 3.0]}, "viscous"),
        ({"coulomb": math.nan}, "coulomb"),
        ({"coulomb": "5"}, "coulomb"),
        ({"width": 0.0}, "width"),
        ({"width": True}, "width"),
        ({"label": ""}, "label"),
    ],
)
def test_bad_values_are_refused_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(FrictionError, match=rf"^f\.{field}: got .*, expected ") as info:
        Friction(**kwargs, owner="f")
    assert info.value.field == field


_STUDY = """
[[controllers]]
name = "ctc-arm"
[simulation]
T = 1.0
reference = "plant"
[axes]
plant = ["arm"]
"""


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        ("[{ label = 'x', viscous = -1 }]", r"axes\.friction\[0\]\.viscous: got -1, expected num"),
        (
            "[{ label = 'none' }, { label = 'b', coulomb = [1, -2] }]",
            r"axes\.friction\[1\]\.coulomb: got \[1, -2\], expected numbers ≥ 0",
        ),
        ("[{ width = 0 }]", r"axes\.friction\[0\]\.width: got 0, expected a number > 0"),
        ("[{ label = 'none', viscous = 1 }]", r"axes\.friction\[0\]\.label: got 'none'"),
        ("[{ label = 'a' }, { label = 'a', viscous = 1 }]", r"axes\.friction\[1\]\.label"),
        ("[{ label = 'a', stiction = 1 }]", r"axes\.friction\[0\]\.stiction: unknown key"),
    ],
)
def test_the_axis_refuses_bad_entries_naming_the_field(axis: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        parse_config(_STUDY + f"friction = {axis}\n")


def test_the_axis_leaves_frictionless_run_ids_alone_and_describes_its_rows() -> None:
    plain = expand_runs(parse_config(_STUDY))
    both = expand_runs(
        parse_config(
            _STUDY + "friction = [{ label = 'none' }, "
            "{ label = 'joints', viscous = [2.0, 0.6], coulomb = 5.0, width = 0.02 }]\n"
        )
    )
    assert [s.run_id for s in both[:1]] == [s.run_id for s in plain]
    assert len({s.run_id for s in both}) == 2
    spec = both[1]
    assert spec.scenario.friction == Friction((2.0, 0.6), (5.0, 5.0), 0.02, "joints")
    row = spec.flat()
    assert (row["friction"], row["viscous1"], row["viscous2"]) == ("joints", 2.0, 0.6)
    assert (row["coulomb1"], row["coulomb2"], row["friction_width"]) == (5.0, 5.0, 0.02)
    assert plain[0].flat()["friction"] == "none"
    config = parse_config(_STUDY)
    text = _canonical(plain[0].controller, plain[0].scenario, config, 1, 10)
    assert "friction" not in text


def test_a_scenario_takes_friction_by_label_or_table() -> None:
    text = (
        _STUDY
        + "friction = [{ label = 'none' }, { label = 'joints', viscous = 1.0 }]\n"
        + "[[scenarios]]\nlabel = 's1'\nplant = 'arm'\nfriction = 'joints'\n"
        + "initial_angles = [0.1, 0.1]\n"
        + "[[scenarios]]\nlabel = 's2'\nplant = 'arm'\nfriction = { coulomb = 2.0 }\n"
    )
    runs = expand_runs(parse_config(text))
    frictions = {s.scenario.source: s.scenario.friction for s in runs}
    assert frictions["s1"].viscous == (1.0, 1.0)
    assert frictions["s2"].coulomb == (2.0, 2.0)
    assert frictions["s2"].label == "b (0, 0), c (2, 2), w 0.01"
    with pytest.raises(ConfigError, match=r"scenarios\[0\]\.friction: got 'nope'"):
        parse_config(_STUDY + "[[scenarios]]\nlabel = 's'\nplant = 'arm'\nfriction = 'nope'\n")


def test_the_friction_finding_names_whom_friction_hurts_or_helps(monkeypatch) -> None:
    """A controller counts as changed only when its paired interval clears the ±1 % margin."""
    import types

    from reports.sections import arm_friction
    from reports.stats.pairing import ConditionRatio

    def ratio(controller: str, median: float, ci: tuple[float, float] | None) -> ConditionRatio:
        return ConditionRatio(
            controller, "rms_tail", {}, {}, (), 18, 18, 18, 18, median, ci, (median, median), 18
        )

    ratios = [
        arm_friction.FrictionRatios(
            name, "joint friction", ratio(name, m, ci), ratio(name, 1, None)
        )
        for name, m, ci in (
            ("hurt", 2.0, (1.5, 2.5)),
            ("barely", 1.001, (1.0005, 1.002)),  # beyond 1 but within the ±1 % margin
            ("helped", 0.5, (0.3, 0.7)),
            ("wide", 1.2, (0.8, 1.9)),
        )
    ]
    monkeypatch.setattr(arm_friction, "friction_ratios", lambda arm: ratios)
    metrics = pd.DataFrame(
        {
            "friction": ["joint friction"],
            "viscous1": [2.0],
            "viscous2": [0.6],
            "coulomb1": [5.0],
            "coulomb2": [2.0],
            "friction_width": [0.01],
        }
    )
    report = types.SimpleNamespace(equivalence=0.01)
    arm = types.SimpleNamespace(metrics=metrics, record=types.SimpleNamespace(report=report))
    (text,) = arm_friction.friction_findings(arm)  # type: ignore[arg-type]
    assert "worse for hurt 2× (95 % CI 1.5× to 2.5×, 18 units)" in text
    assert "better for helped 0.5×" in text
    assert "no change shown (an interval reaching within ±1 % of 1) for barely, wide" in text
    assert "b = (2, 0.6) N·m s/rad, c = (5, 2) N·m, w = 0.01 rad/s" in text


def test_the_columns_are_the_label_and_every_packed_number() -> None:
    """``columns()`` said "its label and its five numbers" and returns seven."""
    friction = Friction((2.0, 0.6), (5.0, 2.0), 0.02, carriage_viscous=3.0, carriage_coulomb=1.0)
    columns = friction.columns()
    assert next(iter(columns)) == "friction"
    assert list(columns.values())[1:] == list(friction.as_array())
    assert friction.columns.__doc__ is not None
    assert "five" not in friction.columns.__doc__


@pytest.mark.parametrize(
    ("kwargs", "active"),
    [
        ({}, False),
        ({"viscous": 1.0}, True),
        ({"coulomb": (0.0, 1.0)}, True),
        ({"carriage_viscous": 1.0}, True),
        ({"carriage_coulomb": 1.0}, True),
        ({"width": 0.5}, False),
    ],
)
def test_friction_is_none_only_with_every_coefficient_zero(kwargs: dict, active: bool) -> None:
    """The module docstring: every coefficient zero, the joints' and the carriage's, is none."""
    assert Friction(**kwargs).active is active
