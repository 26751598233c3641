"""Which nominal parameters a model-based controller packs, given the model it is told to use.

A controller names its model by a plant (``nominal_model = "arm"``) and may be given its
parameters (``nominal``, e.g. a mass-mismatched :class:`~afsmc.plant.PendulumParameters`).
When it is not given them, the registry's factories hand it the pendulum's nominal
:data:`~afsmc.plant.NOMINAL`; :func:`nominal_for` replaces that default by the named plant's own
nominal parameters when the plant is of another family.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from afsmc.plant import NOMINAL
from afsmc.plants.contract import Plant
from afsmc.plants.registry import PlantLoadError, available_plants, get_plant

__all__ = ["PackedParameters", "checked_fuzzy_model", "nominal_for"]


class PackedParameters:
    """A plant's packed parameter vector behind the ``as_array()`` of the parameter classes.

    Parameters
    ----------
    plant : str
        The registered plant the values parameterise (kept as the attribute ``plant``).
    values : array_like
        Its packed parameters, kept as a contiguous float64 array (:meth:`as_array` returns a
        copy).
    """

    def __init__(self, plant: str, values: np.ndarray) -> None:
        self.plant = plant
        self._values = np.ascontiguousarray(values, dtype=np.float64)

    def as_array(self) -> np.ndarray:
        """The packed vector (a copy)."""
        return self._values.copy()

    def __repr__(self) -> str:
        return f"PackedParameters({self.plant!r}, {self._values.tolist()!r})"


def nominal_for(owner: str, model: str, given: Any) -> Any:
    """The nominal parameters of a controller whose model is plant ``model``.

    Parameters
    ----------
    owner : str
        Field named in errors, e.g. ``"smc.nominal"``.
    model : str
        The registered plant the controller models.
    given : object
        What the factory received: the pendulum's default :data:`~afsmc.plant.NOMINAL` (the
        user gave nothing), or parameters with ``as_array()``.

    Returns
    -------
    object with ``as_array()``

    Raises
    ------
    TypeError
        If ``given`` has no ``as_array()``, or gives a vector of another length than the
        plant's.
    """
    plant = get_plant(model)
    if given is NOMINAL and plant.family != "pendulum":
        return PackedParameters(model, plant.packed())
    if not hasattr(given, "as_array"):
        raise TypeError(f"{owner}: got {given!r}, expected the parameters of plant {model!r}")
    size, expected = len(given.as_array()), len(plant.packed())
    if size != expected:
        raise TypeError(
            f"{owner}: got {given!r} ({size} packed values), expected the parameters of plant "
            f"{model!r} ({expected} values)"
        )
    return given


def checked_fuzzy_model(owner: str, name: object, *, compiled: bool = False) -> Plant:
    """The plant a controller built on the paper's pendulum or on a plant's own model names.

    The controllers whose design is tied to the paper's model (its fit, bounds and
    certificates: ``afsmc``, ``fsmc``, ``sta-smc``) serve either the paper's pendulum
    (``"paper"``, their original path) or a plant of another family through that plant's own
    declaration; a second model of the pendulum family (``"rigid"``) has no such path.

    Parameters
    ----------
    owner : str
        Field named in errors, e.g. ``"AFSMC.nominal_model"``.
    name : object
        The value given.
    compiled : bool
        Also require a built-in compiled model (:attr:`Plant.model_code`), for a kernel that
        inlines it.

    Returns
    -------
    Plant

    Raises
    ------
    ValueError
        Naming ``owner`` and the value, if it is not a registered plant, is a pendulum-family
        plant other than ``"paper"``, or (``compiled``) has no compiled model.
    """
    try:
        plant = get_plant(name) if isinstance(name, str) else None
    except (KeyError, PlantLoadError):
        plant = None
    if plant is None:
        known = ", ".join(repr(p) for p in available_plants())
        raise ValueError(f"{owner}: got {name!r}, expected a registered plant ({known})")
    if plant.family == "pendulum" and plant.name != "paper":
        raise ValueError(
            f"{owner}: got {name!r}, expected 'paper' or a plant of another family than the "
            "pendulum (the pendulum's design is the paper model's)"
        )
    if compiled and plant.model_code is None:
        raise ValueError(
            f"{owner}: got {name!r}, expected a plant with a built-in compiled model "
            "(afsmc.plant_models)"
        )
    return plant
