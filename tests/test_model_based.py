"""The shared base of the model-based controllers (:mod:`afsmc.model_based`): every built-in
controller uses it, and its own behaviour (the model checked by field, the family following
the model, the parameters resolved, the shared describe() and information())."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

from afsmc.model_based import ModelBasedController, ModelRule, checked_nominal_type
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plants.arm_model import ARM_NOMINAL, ArmParameters
from afsmc.plants.nominal import PackedParameters
from afsmc.plants.registry import get_plant
from afsmc.registry import available_controllers, make_controller

BUILT_IN = [
    name
    for name in available_controllers()
    if type(make_controller(name)).__module__.split(".")[0] in ("afsmc", "baselines")
]
"""The controllers this project registers (a plugin installed beside it is left out)."""

WITH_MODEL_FIELD = {
    "smc": "smc",
    "smc-boundary": "smc",
    "smc-matched": "smc",
    "smc-matched-boundary": "smc",
    "sta-smc": "sta-smc",
    "lqr": "lqr",
    "lqr-carriage": "lqr-carriage",
    "afsmc": "AFSMC",
    "afsmc-cl": "afsmc-cl",
    "fsmc": "fsmc: AFSMC",  # fsmc's fields are the AFSMC's, re-raised under its name
}
"""Controller → the owner its ``nominal_model`` errors name."""


def test_the_built_in_controllers_are_all_there() -> None:
    assert set(BUILT_IN) >= {*WITH_MODEL_FIELD, "ctc-arm", "slotine-li"}


@pytest.mark.parametrize("name", BUILT_IN)
def test_every_built_in_controller_is_model_based_and_serves_its_models_family(
    name: str,
) -> None:
    controller = make_controller(name)
    assert isinstance(controller, ModelBasedController), type(controller)
    assert controller.plant_family == get_plant(controller.nominal_model).family
    assert controller.tags().plant_family == controller.plant_family
    assert controller.model.name == controller.nominal_model


@pytest.mark.parametrize("name", sorted(WITH_MODEL_FIELD))
def test_a_bad_model_name_is_refused_by_field(name: str) -> None:
    owner = re.escape(WITH_MODEL_FIELD[name])
    with pytest.raises(ValueError, match=rf"^{owner}\.nominal_model: got 'bogus', expected"):
        make_controller(name, nominal_model="bogus")


@pytest.mark.parametrize("name", ["smc", "sta-smc", "lqr", "afsmc", "afsmc-cl", "fsmc"])
def test_the_family_follows_the_model(name: str) -> None:
    on_arm = make_controller(name, nominal_model="arm")
    assert (on_arm.nominal_model, on_arm.plant_family) == ("arm", "arm")
    assert make_controller(name).plant_family == "pendulum"
    # the pendulum's default parameters are replaced by the arm's own
    assert np.array_equal(on_arm.nominal_packed(), get_plant("arm").packed())


def test_the_carriage_lqr_refuses_a_model_of_another_family_by_field() -> None:
    # it divided by zero on the arm's linearisation before the base checked the family
    with pytest.raises(ValueError, match=r"^lqr-carriage\.nominal_model: got 'arm', expected"):
        make_controller("lqr-carriage", nominal_model="arm")
    assert make_controller("lqr-carriage", nominal_model="rigid").plant_family == "pendulum"


def test_given_parameters_of_the_wrong_class_are_refused_by_field() -> None:
    with pytest.raises(TypeError, match=r"^sta-smc\.nominal: got .*, expected PendulumParameters$"):
        make_controller("sta-smc", nominal=ARM_NOMINAL)
    with pytest.raises(TypeError, match=r"^ctc-arm\.nominal: got .*, expected ArmParameters$"):
        make_controller("ctc-arm", nominal=NOMINAL)
    with pytest.raises(TypeError, match=r"^AFSMC\.nominal: got .*, expected the parameters of"):
        make_controller("afsmc", nominal=object())  # an AttributeError before the base


class _Toy(ModelBasedController):
    """A model-based controller of the test's own, with no kernel: the base's behaviour only."""

    model_rule = ModelRule("toy")

    def __init__(self, nominal_model: str = "paper", nominal: Any = NOMINAL, K: float = 1.0):
        super().__init__(nominal_model, nominal, "toy")
        self.K = K

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def described_parameters(self) -> dict[str, Any]:
        return {"K": self.K}


def test_the_base_checks_the_model_and_sets_the_family() -> None:
    with pytest.raises(ValueError, match=r"^toy\.nominal_model: got 'bogus', expected one of"):
        _Toy("bogus")
    with pytest.raises(ValueError, match=r"^toy\.nominal_model: got 3, expected one of"):
        _Toy(3)  # type: ignore[arg-type]
    for model, family in (("paper", "pendulum"), ("rigid", "pendulum"), ("arm", "arm")):
        toy = _Toy(model)
        assert (toy.nominal_model, toy.plant_family, toy.model.family) == (model, family, family)


def test_the_base_resolves_the_parameters() -> None:
    heavy = PendulumParameters(m1=0.75)
    assert _Toy(nominal=heavy).nominal is heavy  # given parameters are kept
    assert _Toy().nominal is NOMINAL
    on_arm = _Toy("arm")  # the pendulum's default replaced by the arm's own
    assert isinstance(on_arm.nominal, PackedParameters)
    assert np.array_equal(on_arm.nominal_packed(), get_plant("arm").packed())
    assert on_arm.nominal_packed().dtype == np.float64
    assert on_arm.nominal_code() != _Toy().nominal_code()
    with pytest.raises(TypeError, match=r"^toy\.nominal: got .*, expected the parameters of"):
        _Toy(nominal=object())


def test_a_rule_restricts_families_and_classes() -> None:
    rule = ModelRule("pend", families=("pendulum",), typed={"pendulum": PendulumParameters})
    with pytest.raises(ValueError, match=r"^pend\.nominal_model: got 'arm', expected one of "):
        rule.plant("arm")
    assert rule.plant("rigid").family == "pendulum"
    with pytest.raises(TypeError, match=r"^pend\.nominal: got .*, expected PendulumParameters$"):
        rule.nominal(get_plant("paper"), ARM_NOMINAL)
    assert ModelRule("s", parameters=False).nominal(get_plant("arm"), None) is None
    design = ModelRule("d", design=True)  # the paper's design: "paper" or another family
    with pytest.raises(ValueError, match=r"^d\.nominal_model: got 'rigid', expected 'paper'"):
        design.plant("rigid")
    assert checked_nominal_type("o", ARM_NOMINAL, ArmParameters) is ARM_NOMINAL


def test_the_base_describes_and_declares_the_model() -> None:
    assert _Toy("arm", K=2.0).describe() == {"name": "toy", "K": 2.0, "nominal_model": "arm"}
    assert list(_Toy().describe()) == ["name", "K", "nominal_model"]

    class Quiet(_Toy):
        describes_model = "unless-paper"

    assert "nominal_model" not in Quiet().describe()
    assert Quiet("arm").describe()["nominal_model"] == "arm"
    info = _Toy("rigid").model_information("none: K is a given design value")
    assert info.drift == "f(x): the nominal (rigid) model's, state dependent"
    assert info.gain == "G(x): the nominal (rigid) model's, state dependent"
    assert (info.disturbance, info.reference) == ("none", "y_d, ẏ_d, ÿ_d")
    drift, gain = _Toy().nominal_terms("frozen", named=False)
    assert drift == "f(x): the nominal model's, frozen"
    assert gain == "G(x): the nominal model's, frozen"
