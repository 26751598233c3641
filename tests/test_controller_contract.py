"""The controller contract of afsmc.controller, checked for every registered controller.

The contract itself is :mod:`afsmc.checks` (the checks a plugin author runs too); this file
adds what concerns the factories: names, parameter validation, a run in the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from afsmc.checks import nominal_inputs, parametrize_with_checks
from afsmc.controller import Controller
from afsmc.registry import available_controllers, make_controller
from afsmc.signals.reference import PAPER_REFERENCE
from study.sim.simulator import SimulationSettings, simulate

NAMES = available_controllers()
X0 = np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # angles, rates, carriage
TS = 1e-3


@pytest.fixture(scope="module", params=NAMES)
def controller(request: pytest.FixtureRequest) -> Controller:
    return make_controller(request.param)


def _inputs(t: float = 0.37) -> tuple[np.ndarray, np.ndarray]:
    """A state off the reference (so s ≠ 0 and every term is exercised) and r(t)."""
    return np.array([0.12, -0.05, 0.3, -0.2, 0.4, -0.3, 0.2, 0.1]), PAPER_REFERENCE(t)


def _numeric_fields(info: dict[str, Any]) -> list[str]:
    """Names of the numeric (scalar or array) parameters a controller describes."""
    fields = []
    for key, value in info.items():
        if key == "name" or isinstance(value, (bool, str, dict)):
            continue
        try:
            array = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            continue
        if array.size:
            fields.append(key)
    return fields


def test_the_paper_and_every_baseline_are_registered() -> None:
    assert {"afsmc", "smc", "smc-boundary", "lqr", "fsmc"} <= set(NAMES)


@parametrize_with_checks([make_controller(name) for name in NAMES])
def test_contract(controller: Controller, check: Callable[[Controller], None]) -> None:
    check(controller)


def test_a_rebuilt_controller_gives_the_same_step(controller: Controller) -> None:
    x, r = nominal_inputs()
    first = controller.step(0.37, TS, x, r, controller.initial_state(X0))
    rebuilt = make_controller(controller.name)
    again = rebuilt.step(0.37, TS, x, r, rebuilt.initial_state(X0))
    assert first.u.tobytes() == again.u.tobytes()


def test_runs_in_the_simulator(controller: Controller) -> None:
    """On the pendulum from the paper's x0, or on the plant of the controller's own family."""
    if controller.plant_family in (None, "pendulum"):
        result = simulate(controller, x0=X0, settings=SimulationSettings(T=0.5))
    else:
        result = simulate(
            controller, plant_model=controller.plant_family, settings=SimulationSettings(T=0.5)
        )
    assert result.success, result.message
    assert np.all(np.isfinite(result.inputs))


def test_step_takes_eight_states_or_four_with_the_carriage_at_rest(
    controller: Controller,
) -> None:
    x, r = _inputs()
    at_rest = np.r_[x[:4], np.zeros(4)]
    full = controller.step(0.37, TS, at_rest, r, controller.initial_state(X0))
    short = controller.step(0.37, TS, x[:4], r, controller.initial_state(X0))
    assert full.u.tobytes() == short.u.tobytes()
    with pytest.raises(ValueError, match=r"x: got shape \(6,\), expected \(8,\)"):
        controller.step(0.37, TS, x[:6], r, controller.initial_state(X0))


def test_rejects_an_unknown_parameter(controller: Controller) -> None:
    with pytest.raises(TypeError, match="no_such_parameter"):
        make_controller(controller.name, no_such_parameter=1.0)


def test_rejects_a_non_finite_value_for_every_numeric_parameter(controller: Controller) -> None:
    fields = _numeric_fields(controller.describe())
    assert fields, "a controller must describe its parameters"
    for field in fields:
        with pytest.raises((TypeError, ValueError), match=rf"\b{field}\b"):
            make_controller(controller.name, **{field: math.nan})
