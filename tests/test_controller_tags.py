"""Controller tags (afsmc.controller.ControllerTags): what they say of the built-ins, how they
drive result reuse and the contract's checks, and the round trip from a recorded description."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from afsmc import registry
from afsmc.checks import check_controller, check_rebuilds_from_its_description, yield_checks
from afsmc.controller import ControllerStep
from afsmc.python_controller import PythonController
from afsmc.registry import available_controllers, make_controller
from baselines.model_smc import ModelSlidingMode, SMCParameters
from study.run.execution import build_controller, clear_controllers


@pytest.mark.parametrize("name", available_controllers())
def test_every_built_in_is_reusable_and_says_what_it_is(name: str) -> None:
    controller = make_controller(name)
    tags = controller.tags()
    assert tags.reusable
    assert not tags.python
    assert tags.plant_family == controller.plant_family
    assert tags.stateful == (len(controller.initial_state(np.zeros(8))) > 0)
    assert tags.learns == (name in ("afsmc", "afsmc-cl"))


def test_building_asks_for_the_reuse_tag_without_calling_the_controller(
    registered: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A plugin may count its calls (the Ctrl-C test does): the runner's build must not call
    initial_state or any other method of the controller to decide on reuse."""
    calls = []
    monkeypatch.setattr(Declared, "initial_state", lambda self, x0: calls.append(1) or np.zeros(2))
    clear_controllers()
    build_controller("declared", {})
    assert calls == []


def test_stateless_and_stateful_controllers_are_told_apart() -> None:
    assert not make_controller("lqr").tags().stateful  # u = −K x
    assert make_controller("afsmc").tags().stateful  # θ, w and the integral of e


class Subclassed(ModelSlidingMode):
    """A plugin's subclass of a built-in: it may build itself differently, so it is not
    reusable until it says so."""


class Declared(ModelSlidingMode):
    """A plugin's controller that declares itself reusable: it is, from any module."""

    reusable = True


class Lying(ModelSlidingMode):
    """describe() says K = 1 whatever K it packs."""

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "K": (1.0, 1.0)}


class Recording(PythonController):
    name = "recording"

    def step(self, t, dt, x, r, z) -> ControllerStep:  # type: ignore[no-untyped-def]
        return ControllerStep(u=np.zeros(2), state=z.copy())


@pytest.fixture
def registered() -> Iterator[None]:
    names = {
        "subclassed": lambda **kw: Subclassed(SMCParameters(**kw), name="subclassed"),
        "lying": lambda **kw: Lying(SMCParameters(**{"K": (2.0, 2.0), **kw}), name="lying"),
        "recording": lambda **kw: Recording(),
        "declared": lambda **kw: Declared(SMCParameters(**kw), name="declared"),
    }
    for name, factory in names.items():
        registry.register_controller(name, factory)
    yield
    for name in names:
        registry.unregister_controller(name)
    clear_controllers()


def test_reuse_follows_the_tags_not_the_module(registered: None) -> None:
    assert not Subclassed().tags().reusable  # not inherited from ModelSlidingMode
    assert Recording().tags().python
    assert not Recording().tags().reusable
    clear_controllers()
    assert build_controller("smc", {}) is build_controller("smc", {})  # reused
    assert build_controller("subclassed", {}) is not build_controller("subclassed", {})
    assert build_controller("recording", {}) is not build_controller("recording", {})
    assert build_controller("declared", {}) is build_controller("declared", {})  # its own word


def test_a_description_that_hides_a_parameter_fails_the_round_trip(registered: None) -> None:
    lying = make_controller("lying")
    with pytest.raises(AssertionError, match="packs other parameters"):
        check_rebuilds_from_its_description(lying)
    results = check_controller(lying, on_fail=None)
    failed = {r.check_name for r in results if r.status == "failed"}
    assert failed == {"check_rebuilds_from_its_description"}
    check_rebuilds_from_its_description(make_controller("subclassed"))  # an honest one passes


def test_an_undeclared_derived_key_fails_the_round_trip(monkeypatch: pytest.MonkeyPatch) -> None:
    afsmc = make_controller("afsmc")
    check_rebuilds_from_its_description(afsmc)
    monkeypatch.setattr(type(afsmc), "derived_parameters", ())
    with pytest.raises(AssertionError, match="derived_parameters"):
        check_rebuilds_from_its_description(afsmc)


def test_only_a_registered_controller_is_held_to_the_round_trip() -> None:
    named = [check.__name__ for check in yield_checks(make_controller("smc"))]
    assert "check_rebuilds_from_its_description" in named
    unnamed = ModelSlidingMode(name="not-in-the-registry")
    assert "check_rebuilds_from_its_description" not in [c.__name__ for c in yield_checks(unnamed)]
