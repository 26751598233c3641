"""The generated catalogue page: every registered plant and controller, every parameter
documented (the directive's text is rendered here as the documentation build renders it)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

from afsmc.plants.registry import available_plants, get_plant
from afsmc.registry import available_controllers, make_controller

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "_ext"))
afsmc_docs = pytest.importorskip("afsmc_docs")
pytest.importorskip("numpydoc")


def test_the_plant_catalogue_lists_every_plant_with_every_parameter():
    text = afsmc_docs.plant_catalogue()
    for name in available_plants():
        plant = get_plant(name)
        assert f"Plant ``{name}``" in text
        for key in plant.parameters:
            assert f"``{key}``" in text
        assert all(plant.parameter_docs.get(key) for key in plant.parameters), (
            f"plant {name}: a parameter without words and unit"
        )


@pytest.mark.parametrize("name", available_controllers())
def test_every_parameter_of_every_controller_has_its_meaning_in_the_catalogue(name):
    controller = make_controller(name)
    params = controller.params
    assert dataclasses.is_dataclass(params), f"{name}: no parameters dataclass"
    docs = afsmc_docs._field_docs(type(params))
    missing = [f.name for f in dataclasses.fields(params) if f.init and not docs.get(f.name)]
    assert not missing, f"{name}: parameters without a numpydoc entry: {missing}"
    text = afsmc_docs.controller_catalogue()
    assert f"Controller ``{name}``" in text
    for f in dataclasses.fields(params):
        if f.init:
            assert f"``{f.name}``" in text
