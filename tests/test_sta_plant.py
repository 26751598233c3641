"""baselines.sta_plant: plant_perturbation raises when, and only when, its docstring says: the
smallest M_ii − |M_ij| over the family is not positive (β ≥ 1 alone is no error)."""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Iterator

import numpy as np
import pytest

from afsmc.plants.arm import ARM
from afsmc.plants.registry import register_plant, unregister_plant
from baselines.sta_plant import plant_perturbation

NOMINAL = ARM.packed()


def _arm_whose_gain_is_scaled_off_nominal(name: str, scale: float) -> str:
    """The arm with G × ``scale`` wherever the parameters are not the nominal ones."""

    def drift_and_gain(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, G = ARM.drift_and_gain(x, p)
        return f, np.asarray(G) * (1.0 if np.array_equal(p, NOMINAL) else scale)

    return register_plant(dataclasses.replace(ARM, name=name, drift_and_gain=drift_and_gain)).name


@pytest.fixture
def scaled() -> Iterator[dict[str, str]]:
    names = {
        "strong": _arm_whose_gain_is_scaled_off_nominal("arm-strong-gain", 3.0),
        "flipped": _arm_whose_gain_is_scaled_off_nominal("arm-flipped-gain", -1.0),
    }
    yield names
    for name in names.values():
        unregister_plant(name)


def test_beta_at_or_above_one_with_a_positive_lower_bound_is_no_error(
    scaled: dict[str, str],
) -> None:
    bound = plant_perturbation(scaled["strong"], points=3)
    assert bound.beta >= 1.0  # M = 3 I off nominal: β = 2 (and the 5 % margin)
    assert bound.gamma_min > 0.0


def test_a_non_positive_lower_bound_raises_as_documented(scaled: dict[str, str]) -> None:
    with pytest.raises(ValueError, match=r"min \(M_ii − \|M_ij\|\) = .* ≤ 0"):
        plant_perturbation(scaled["flipped"], points=3)
    raises = inspect.getdoc(plant_perturbation).split("Raises")[1]
    assert "M_ii − |M_ij|" in raises
    assert "β ≥ 1" not in raises
