"""The plant contract, its registry, check_plant, and the simulator on any plant."""

from __future__ import annotations

import dataclasses
import math
import re

import numba
import numpy as np
import pytest

from afsmc.plants import registry
from afsmc.plants.arm import ARM, arm_derivative
from afsmc.plants.checks import check_plant, check_plant_reference_within_bounds
from afsmc.plants.contract import DERIVATIVE_SIGNATURE, Plant, StateVariable
from afsmc.plants.pendulum import PAPER_PLANT
from afsmc.plants.registry import (
    PlantLoadError,
    available_plants,
    get_plant,
    plant_module,
    register_plant,
    unregister_plant,
)
from afsmc.registry import make_controller
from study.sim.simulator import SimulationSettings, resolve_plant, simulate


def test_the_built_in_plants_are_registered_through_the_entry_point_group():
    assert {"paper", "rigid", "arm"} <= set(available_plants())
    assert get_plant("arm") is ARM
    assert get_plant("paper").family == get_plant("rigid").family == "pendulum"
    assert get_plant("rigid").nominal_model == "paper"


def test_an_unknown_plant_is_named_with_the_closest_known_one():
    with pytest.raises(KeyError, match=r"unknown plant 'amr'.*did you mean 'arm'"):
        get_plant("amr")


@pytest.mark.parametrize("name", [["x"], {"arm": 1}, 3, None])
def test_a_plant_name_that_is_not_a_str_is_the_documented_key_error(name):
    """A list used to reach the dict look-up first: ``TypeError: unhashable type``."""
    expected = rf"plant: got {re.escape(repr(name))} \(a {type(name).__name__}\), "
    expected += r"expected a plant name \(a str\), one of: .*arm.*paper"
    with pytest.raises(KeyError, match=expected):
        get_plant(name)
    with pytest.raises(KeyError, match=expected):
        plant_module(name)


@pytest.mark.parametrize("name", ["paper", "rigid", "arm"])
def test_every_built_in_plant_passes_check_plant(name):
    results = check_plant(get_plant(name))
    assert results
    assert all(r.status == "passed" for r in results)


def _with(plant: Plant, **changes) -> Plant:
    return dataclasses.replace(plant, name=f"{plant.name}-faulty", **changes)


def test_check_plant_catches_a_gain_that_is_not_the_dynamics():
    def wrong_gain(x, p):
        f, G = ARM.drift_and_gain(x, p)
        return f, 1.01 * G

    results = check_plant(_with(ARM, drift_and_gain=wrong_gain), on_fail=None)
    failed = {r.check_name for r in results if r.status == "failed"}
    assert {"check_plant_drift_and_gain", "check_plant_gain_by_finite_differences"} <= failed


@numba.njit(DERIVATIVE_SIGNATURE)
def _bad_kinematics(x, u, d, p, dx):
    arm_derivative(x, u, d, p, dx)
    dx[0] = 1.0001 * x[2]
    return 0


@numba.njit(DERIVATIVE_SIGNATURE)
def _deaf(x, u, d, p, dx):
    arm_derivative(x, u, d * 0.0, p, dx)
    return 0


@numba.njit(DERIVATIVE_SIGNATURE)
def _mutating(x, u, d, p, dx):
    arm_derivative(x, u, d, p, dx)
    u[0] = 0.0
    return 0


def test_check_plant_catches_wrong_kinematics_and_a_derivative_that_writes_its_inputs():
    kinematics = check_plant(_with(ARM, derivative=_bad_kinematics), on_fail=None)
    assert "check_plant_kinematics" in {r.check_name for r in kinematics if r.status == "failed"}
    deaf = check_plant(_with(ARM, derivative=_deaf), on_fail=None)
    failed = {r.check_name for r in deaf if r.status == "failed"}
    assert failed == {"check_plant_disturbance_enters_linearly"}
    mutating = check_plant(_with(ARM, derivative=_mutating), on_fail=None)
    failed = {r.check_name for r in mutating if r.status == "failed"}
    assert "check_plant_leaves_inputs_alone" in failed


def test_check_plant_catches_a_reference_outside_the_bounds_and_an_ignored_parameter():
    far = dict(ARM.reference, offset=(3.0, 0.0))
    results = check_plant(_with(ARM, reference=far), on_fail=None)
    failed = {r.check_name for r in results if r.status == "failed"}
    assert "check_plant_reference_within_bounds" in failed
    ignored = check_plant(
        _with(
            ARM,
            parameters={**ARM.parameters, "spare": 1.0},
            pack=lambda v: ARM.pack({k: x for k, x in v.items() if k != "spare"}),
            mismatch=("me", "spare"),
        ),
        on_fail=None,
    )
    failed = {r.check_name for r in ignored if r.status == "failed"}
    assert "check_plant_mismatch_changes_parameters" in failed
    with pytest.raises(AssertionError, match="plant 'arm-faulty': check_plant_reference"):
        check_plant(_with(ARM, reference=far))


def test_the_reference_check_holds_x0_to_the_bounds_and_not_to_the_fuzzy_ranges():
    """Its docstring said x0 stays inside "the bounds and the fuzzy ranges"; only the bounds
    are checked (the reference is held to both)."""
    hi = ARM.fuzzy_ranges[0][1]
    outside_ranges = (hi + 0.5, 0.0, 0.0, 0.0)
    assert outside_ranges[0] < ARM.upper[0]
    check_plant_reference_within_bounds(_with(ARM, x0=outside_ranges))
    with pytest.raises(AssertionError, match="is outside the bounds"):
        check_plant_reference_within_bounds(_with(ARM, x0=(ARM.upper[0] + 0.1, 0.0, 0.0, 0.0)))
    doc = " ".join((check_plant_reference_within_bounds.__doc__ or "").split())
    assert "x0 inside the bounds (the fuzzy ranges are not required of x0)" in doc


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"lower": (0.0,) * 4, "upper": (0.0,) * 4}, "lower bound must be below"),
        ({"track_states": (2,)}, "track_states"),
        ({"mismatch": ("nope",)}, "mismatch"),
        ({"fuzzy_ranges": ((1.0, 0.0),) * 4}, "fuzzy_ranges"),
        ({"inputs": ("tau1",)}, "inputs"),
        ({"states": ARM.states[:3]}, "expected 4 to 8"),
        ({"parameter_docs": {"zz": ("?", "")}}, "parameter_docs"),
    ],
)
def test_a_bad_declaration_is_refused_naming_the_field(changes, message):
    with pytest.raises(ValueError, match=message):
        _with(ARM, **changes)
    with pytest.raises(ValueError, match="noise"):
        StateVariable("q", "rad", noise="loud")


def test_register_plant_adds_one_for_this_process_and_refuses_a_taken_name():
    plugin = _with(ARM, model_code=None)
    try:
        register_plant(plugin)
        assert get_plant("arm-faulty") is plugin
        with pytest.raises(ValueError, match="already registered"):
            register_plant(plugin)
        with pytest.raises(ValueError, match="already registered"):
            register_plant(dataclasses.replace(plugin, name="arm"))
    finally:
        unregister_plant("arm-faulty")
    with pytest.raises(TypeError, match="expected a Plant"):
        register_plant("arm")  # type: ignore[arg-type]


class _EntryPoint:
    def __init__(self, obj, value="pkg.mod:OBJ"):
        self.obj, self.value, self.dist = obj, value, None

    def load(self):
        if isinstance(self.obj, Exception):
            raise self.obj
        return self.obj


def test_an_entry_point_that_is_not_a_plant_or_fails_is_named():
    with pytest.raises(PlantLoadError, match=r"'x' .*is a str, expected"):
        registry._load("x", _EntryPoint("a string"))
    with pytest.raises(PlantLoadError, match="failed to load: ImportError: gone"):
        registry._load("x", _EntryPoint(ImportError("gone")))
    with pytest.raises(PlantLoadError, match="declares the name 'arm'"):
        registry._load("x", _EntryPoint(ARM))
    assert registry._load("arm", _EntryPoint(lambda: ARM)) is ARM


def test_the_simulator_passes_a_plant_that_fails_to_load_through(monkeypatch):
    """``resolve_plant`` turns an unknown name into a ValueError but lets a PlantLoadError
    through, which its Raises section now says."""
    broken = {**registry._discovered(), "broken": _EntryPoint(ImportError("gone"))}
    monkeypatch.setattr(registry, "_entry_points", broken)
    with pytest.raises(PlantLoadError, match=r"plant 'broken' .*failed to load: ImportError: gone"):
        resolve_plant("broken")
    with pytest.raises(ValueError, match=r"simulate\.plant_model: unknown plant 'brokn'"):
        resolve_plant("brokn")
    raises = (resolve_plant.__doc__ or "").split("Raises\n    ------\n", 1)[1]
    assert "\n    PlantLoadError\n" in raises


@pytest.mark.parametrize("plant", [ARM, PAPER_PLANT], ids=lambda p: p.name)
def test_the_plugin_path_integrates_a_plant_exactly_as_the_built_in_path(plant):
    """A plant without a compiled model code goes through its derivative in a generic RK4:
    the same arithmetic as the inlined path, so the same numbers bit for bit."""
    plugin = dataclasses.replace(plant, model_code=None)
    controller = make_controller("smc-boundary", nominal_model=plant.nominal_model)
    settings = SimulationSettings(T=1.0, noise_q=1e-3, noise_qdot=1e-2, noise_seed=3)
    inlined = simulate(controller, plant_model=plant, settings=settings)
    generic = simulate(controller, plant_model=plugin, settings=settings)
    assert inlined.success
    assert generic.success
    assert inlined.states.tobytes() == generic.states.tobytes()
    assert inlined.inputs.tobytes() == generic.inputs.tobytes()
    assert inlined.further_states.tobytes() == generic.further_states.tobytes()


def test_the_arm_records_its_own_states_and_fails_at_its_joint_stops():
    controller = make_controller("smc", nominal_model="arm")
    result = simulate(controller, plant_model="arm", settings=SimulationSettings(T=1.0))
    assert result.success
    assert result.further_states.shape == (1001, 0)
    assert "xc" not in result.columns()
    heavy = ARM.packed({"me": 0.5})  # a payload half the model's: K = 1 SMC lets the arm go
    lost = simulate(controller, heavy, plant_model="arm", settings=SimulationSettings(T=3.0))
    assert not lost.success
    assert lost.cause == ARM.limit_cause
    assert np.max(np.abs(lost.states[:, :2])) <= math.pi + 0.1


def test_an_unmeasured_state_reads_zero_and_noise_goes_only_to_its_channel():
    seen = []
    from afsmc.controller import ControllerStep
    from afsmc.python_controller import PythonController

    class Spy(PythonController):
        name = "spy"

        def initial_state(self, x0):
            return np.zeros(0)

        def step(self, t, dt, x, r, z):
            seen.append(np.array(x))
            return ControllerStep(u=np.zeros(2), state=np.zeros(0))

    blind = dataclasses.replace(
        ARM,
        name="arm-blind",
        model_code=None,
        states=(
            ARM.states[0],
            ARM.states[1],
            dataclasses.replace(ARM.states[2], measured=False),
            ARM.states[3],
        ),
    )
    settings = SimulationSettings(T=0.01, noise_q=1e-3)
    simulate(Spy(), plant_model=blind, x0=(0.1, 0.2, 0.3, 0.4), settings=settings)
    first = seen[0]
    assert first[2] == 0.0
    assert first[3] == 0.4
    assert first[0] != 0.1
    assert abs(first[0] - 0.1) < 0.01
    assert np.all(first[4:] == 0.0)


def test_a_runs_fingerprint_holds_its_plants_declaration_and_modules():
    """A plant is found through an entry point, so the run path does not import it: its
    module and its declaration are a part of every run's fingerprint of their own."""
    from study.store.fingerprint import describe_change, plant_part

    arm = plant_part("arm")
    assert {"afsmc.plants.arm", "afsmc.plants.arm_model"} <= set(arm["code"])
    assert arm["declaration"]["upper"] == list(ARM.upper)
    moved = dataclasses.replace(ARM, name="arm-moved-stops", upper=(3.0, 3.0, math.inf, math.inf))
    register_plant(moved)
    try:
        other = plant_part("arm-moved-stops")
    finally:
        unregister_plant("arm-moved-stops")
    assert other["declaration"]["upper"] != arm["declaration"]["upper"]
    old = {"v": 1, "plant": arm}
    new = {"v": 1, "plant": {**arm, "declaration": other["declaration"]}}
    assert describe_change("smc", old, new) == "plant declaration changed"
    edited = {**arm, "code": {**arm["code"], "afsmc.plants.arm": "0" * 64}}
    assert describe_change("smc", old, {"v": 1, "plant": edited}) == (
        "plant code (afsmc.plants.arm) changed"
    )
