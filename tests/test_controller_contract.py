"""The controller contract of afsmc.controller, checked for every registered controller."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from afsmc.controller import (
    N_DIAGNOSTICS,
    STATUS_OK,
    Controller,
    available_controllers,
    make_controller,
)
from study.reference import PAPER_REFERENCE
from study.simulator import SimulationSettings, simulate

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


def test_initial_state_and_parameters(controller: Controller) -> None:
    z0 = controller.initial_state(X0)
    p = controller.parameters()
    for array in (z0, p):
        assert isinstance(array, np.ndarray)
        assert array.dtype == np.float64
        assert array.ndim == 1
        assert array.flags.c_contiguous
        assert np.all(np.isfinite(array))
    assert controller.describe()["name"] == controller.name


def test_one_step(controller: Controller) -> None:
    x, r = _inputs()
    z0 = controller.initial_state(X0)
    before = z0.copy()
    step = controller.step(0.37, TS, x, r, z0)
    assert step.status == STATUS_OK
    assert step.u.shape == (2,)
    assert np.all(np.isfinite(step.u))
    assert step.state.shape == z0.shape
    assert np.all(np.isfinite(step.state))
    assert step.diagnostics.shape == (N_DIAGNOSTICS,)
    assert np.array_equal(z0, before), "step must not touch the caller's state"


def test_step_is_the_kernel(controller: Controller) -> None:
    x, r = _inputs()
    z = controller.initial_state(X0).copy()
    u, diag = np.zeros(2), np.zeros(N_DIAGNOSTICS)
    status = controller.kernel(0.37, TS, x, r, z, controller.parameters(), u, diag)
    step = controller.step(0.37, TS, x, r, controller.initial_state(X0))
    assert status == step.status
    assert u.tobytes() == step.u.tobytes()
    assert z.tobytes() == step.state.tobytes()


def test_determinism(controller: Controller) -> None:
    x, r = _inputs()
    first = controller.step(0.37, TS, x, r, controller.initial_state(X0))
    second = controller.step(0.37, TS, x, r, controller.initial_state(X0))
    assert first.u.tobytes() == second.u.tobytes()
    assert first.state.tobytes() == second.state.tobytes()
    assert np.array_equal(first.diagnostics, second.diagnostics, equal_nan=True)
    rebuilt = make_controller(controller.name)
    third = rebuilt.step(0.37, TS, x, r, rebuilt.initial_state(X0))
    assert first.u.tobytes() == third.u.tobytes()


def test_runs_in_the_simulator(controller: Controller) -> None:
    result = simulate(controller, x0=X0, settings=SimulationSettings(T=0.5))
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
