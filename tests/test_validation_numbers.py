"""What a number is: ``is_number`` and ``checked_number`` agree, numpy scalars included."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from afsmc.hardware.actuator import Actuator, ActuatorError
from afsmc.hardware.friction import Friction, FrictionError
from afsmc.hardware.sensor import Sensor, SensorError
from afsmc.validation import ParameterError, checked_number, is_number

NUMBERS = [50, 50.0, np.int64(50), np.int32(50), np.uint8(50), np.float64(50), np.float32(50)]
NOT_NUMBERS = [True, False, np.bool_(True), np.bool_(False), "50", None, [50], 50j]


@pytest.mark.parametrize("value", NUMBERS, ids=repr)
def test_python_and_numpy_integers_and_floats_are_numbers(value: Any) -> None:
    assert is_number(value)
    assert checked_number("owner", "field", value) == 50.0


@pytest.mark.parametrize("value", NOT_NUMBERS, ids=repr)
def test_bools_and_non_numbers_are_refused_by_both(value: Any) -> None:
    assert not is_number(value)
    with pytest.raises(ParameterError, match=r"owner\.field: got .*, expected a number ≥ 0"):
        checked_number("owner", "field", value)


@pytest.mark.parametrize("value", NUMBERS, ids=repr)
def test_the_hardware_models_take_every_number_with_the_spec_of_the_python_float(
    value: Any,
) -> None:
    """``Actuator(np.float64(50))`` worked and ``Actuator(np.int64(50))`` did not; both now give
    the model (and so the run-id spec) of ``Actuator(50.0)``, which a TOML value gives."""
    assert Actuator(value).spec() == Actuator(50.0).spec() == Actuator(50).spec()
    assert Actuator(value, value) == Actuator(50.0, 50.0)
    assert Friction(value, value, value, carriage_viscous=value).spec() == (
        Friction(50.0, 50.0, 50.0, carriage_viscous=50.0).spec()
    )
    assert Friction(np.array([value, value])) == Friction([50.0, 50.0])
    one = value - 49  # 1 s, the largest delay, of the type of ``value``
    assert Sensor(one, rate_cutoff=value).columns() == Sensor(1.0, rate_cutoff=50.0).columns()


def test_python_numbers_keep_their_exact_spec() -> None:
    """The canonical form of a config's own values (Python int and float) is unchanged."""
    assert Actuator(50, 2000).spec() == {
        "label": "50 Hz, 2000/s",
        "bandwidth": 50.0,
        "rate_limit": 2000.0,
    }
    assert Actuator().spec() == {"label": "ideal", "bandwidth": "inf", "rate_limit": "inf"}
    assert Friction(2, 1).spec() == {
        "label": "b (2, 2), c (1, 1), w 0.01",
        "viscous": [2.0, 2.0],
        "coulomb": [1.0, 1.0],
        "width": 0.01,
    }


@pytest.mark.parametrize("value", [True, np.bool_(True)], ids=repr)
def test_the_hardware_models_refuse_bools(value: Any) -> None:
    with pytest.raises(ActuatorError, match=r"actuator\.bandwidth: got "):
        Actuator(value)
    with pytest.raises(FrictionError, match=r"friction\.width: got "):
        Friction(width=value)
    with pytest.raises(FrictionError, match=r"friction\.viscous: got "):
        Friction(viscous=value)
    with pytest.raises(SensorError, match=r"sensor\.rate_cutoff: got "):
        Sensor(rate_cutoff=value)


def test_a_numpy_nan_is_still_refused() -> None:
    with pytest.raises(ActuatorError, match=r"actuator\.bandwidth: got "):
        Actuator(np.float64(math.nan))
