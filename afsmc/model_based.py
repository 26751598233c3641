"""The shared base of the controllers built on a nominal plant model (issue 23).

A model-based controller names the plant model it believes in (``nominal_model = "arm"``, a
registered plant, or a model fixed by its class) and may be given that model's parameters
(``nominal``, e.g. a mass-mismatched :class:`~afsmc.plant.PendulumParameters`). What every such
controller did for itself is here, once:

* **which models it accepts** and **what its parameters must be**, a :class:`ModelRule`: the
  name is checked, an error naming the field (``"smc.nominal_model: got 'bogus', expected one
  of paper, rigid, arm"``), and the parameters are resolved by
  :func:`afsmc.plants.nominal.nominal_for` (the pendulum's default replaced by the named
  plant's own) or, on the families where the controller needs a given class, checked to be
  one (``"sta-smc.nominal: got …, expected PendulumParameters"``);
* **the family it serves**, :attr:`~afsmc.controller.Controller.plant_family`, which follows
  the model;
* **the model's packed parameters** and compiled model code, for the kernel's ``p``
  (:meth:`ModelBasedController.nominal_packed`, :meth:`~ModelBasedController.nominal_code`);
* **the shared part of** :meth:`~afsmc.controller.Controller.information` (the nominal f(x)
  and G(x), state dependent: :meth:`~ModelBasedController.nominal_terms`,
  :meth:`~ModelBasedController.model_information`) **and of**
  :meth:`~afsmc.controller.Controller.describe` (``name``, the controller's own parameters,
  then ``nominal_model``: :meth:`~ModelBasedController.described_parameters`).

A subclass declares its rule (``model_rule``), calls ``super().__init__(model, nominal, name)``
first in its own ``__init__`` and keeps only what is its own: its parameters, kernel, packing,
the rest of its information. A controller that uses no model, or a plugin that does not use
this base, derives from :class:`~afsmc.controller.Controller` as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from afsmc.controller import Controller
from afsmc.information import ControllerInformation
from afsmc.plant_models import PLANT_MODELS, model_code
from afsmc.plants.contract import Plant
from afsmc.plants.nominal import checked_fuzzy_model, nominal_for
from afsmc.plants.registry import get_plant

__all__ = ["REFERENCE_READ", "ModelBasedController", "ModelRule", "checked_nominal_type"]

REFERENCE_READ = "y_d, ẏ_d, ÿ_d"
"""What a model-based law reads of the reference (its :class:`ControllerInformation`)."""


def checked_nominal_type(owner: str, given: Any, kind: type) -> Any:
    """``given`` if it is a ``kind``, else a ``TypeError`` naming ``owner``'s ``nominal`` field.

    Parameters
    ----------
    owner : str
        The controller named in the error, e.g. ``"sta-smc"``.
    given : object
        The nominal parameters given.
    kind : type
        The class they must be an instance of, e.g. :class:`~afsmc.plant.PendulumParameters`.

    Returns
    -------
    object
        ``given`` itself.

    Raises
    ------
    TypeError
        ``"<owner>.nominal: got <given>, expected <kind>"``.
    """
    if not isinstance(given, kind):
        raise TypeError(f"{owner}.nominal: got {given!r}, expected {kind.__name__}")
    return given


@dataclass(frozen=True)
class ModelRule:
    """Which plant models a controller may name, and what its nominal parameters must be.

    Attributes
    ----------
    owner : str
        The controller named in errors: ``"<owner>.nominal_model"``, ``"<owner>.nominal"``.
    design : bool
        False (default): a built-in compiled model (:data:`afsmc.plant_models.PLANT_MODELS`:
        ``"paper"``, ``"rigid"``, ``"arm"``, checked by :func:`~afsmc.plant_models.model_code`).
        True: the controller's design is the paper model's, so ``"paper"`` or a registered plant
        of another family (:func:`~afsmc.plants.nominal.checked_fuzzy_model`).
    compiled : bool
        With ``design``, also require a built-in compiled model (a kernel that inlines it).
    families : tuple of str, optional
        The plant families the controller serves (None: any the models above belong to).
    typed : mapping of str to type
        Family → the class the given parameters must be an instance of on that family
        (:func:`checked_nominal_type`); on any other family they are resolved by
        :func:`~afsmc.plants.nominal.nominal_for`.
    parameters : bool
        False: the controller uses the model's structure alone and is given no parameters
        (its ``nominal`` is None).
    """

    owner: str
    design: bool = False
    compiled: bool = False
    families: tuple[str, ...] | None = None
    typed: Mapping[str, type] = field(default_factory=dict)
    parameters: bool = True

    def plant(self, name: object) -> Plant:
        """The plant declaration of the model ``name``, checked against the rule.

        Parameters
        ----------
        name : object
            The ``nominal_model`` given.

        Returns
        -------
        Plant

        Raises
        ------
        ValueError
            Naming ``<owner>.nominal_model``, the value and the models expected.
        """
        where = f"{self.owner}.nominal_model"
        if self.design:
            plant = checked_fuzzy_model(where, name, compiled=self.compiled)
        else:
            model_code(where, name)
            plant = get_plant(str(name))
        if self.families is not None and plant.family not in self.families:
            served = [m for m in PLANT_MODELS if get_plant(m).family in self.families]
            raise ValueError(
                f"{where}: got {name!r}, expected one of {', '.join(served)} (a model of the "
                f"{' or '.join(self.families)} family)"
            )
        return plant

    def nominal(self, plant: Plant, given: Any) -> Any:
        """The nominal parameters a controller of model ``plant`` packs, given ``given``.

        Parameters
        ----------
        plant : Plant
            The model (:meth:`plant`).
        given : object
            What the controller received (the factories' default is the pendulum's
            :data:`~afsmc.plant.NOMINAL`, which a model of another family replaces by its own).

        Returns
        -------
        object with ``as_array()``, or None without :attr:`parameters`

        Raises
        ------
        TypeError
            Naming ``<owner>.nominal``, if ``given`` is not parameters of that model.
        """
        if not self.parameters:
            return None
        kind = self.typed.get(plant.family)
        if kind is not None:
            return checked_nominal_type(self.owner, given, kind)
        return nominal_for(f"{self.owner}.nominal", plant.name, given)


class ModelBasedController(Controller):
    """Base of the controllers built on a nominal plant model (module docstring).

    Parameters
    ----------
    nominal_model : str
        The model's name (a registered plant), checked by :attr:`model_rule`.
    nominal : object
        The model's parameters as given (see :meth:`ModelRule.nominal`).
    name : str
        Registry name carried into results.

    Attributes
    ----------
    nominal_model : str
        The model's name.
    nominal : object with ``as_array()``, or None
        The parameters the controller believes in (None for a structure-only rule).
    plant_family : str
        The model's family: the plants the controller serves.

    Raises
    ------
    ValueError, TypeError
        From :meth:`ModelRule.plant` and :meth:`ModelRule.nominal`, naming the field.
    """

    model_rule: ClassVar[ModelRule]
    """The models the class accepts and what their parameters must be."""
    describes_model: ClassVar[Literal["always", "unless-paper", "never"]] = "always"
    """Whether :meth:`describe` ends with ``nominal_model``: always; only when it is not
    ``"paper"`` (so a pendulum controller's description, and the fingerprints hashing it, are
    those of before it had the choice); never (a model fixed by the class)."""
    nominal_model: str
    nominal: Any

    def __init__(self, nominal_model: str, nominal: Any, name: str) -> None:
        plant = self.model_rule.plant(nominal_model)
        self.nominal_model = nominal_model
        self.plant_family = plant.family
        self.nominal = self.model_rule.nominal(plant, nominal)
        self.name = name

    @property
    def model(self) -> Plant:
        """The model's plant declaration (:func:`afsmc.plants.registry.get_plant`)."""
        return get_plant(self.nominal_model)

    def nominal_packed(self) -> np.ndarray:
        """The nominal model's packed parameters (a new float64 vector), for the kernel's p."""
        return np.asarray(self.nominal.as_array(), dtype=np.float64)

    def nominal_code(self) -> int:
        """The model's :class:`~afsmc.plant_models.PlantModel` code, for a kernel that switches
        on it (raises ``ValueError`` naming ``<owner>.nominal_model`` for a model without one)."""
        return model_code(f"{self.model_rule.owner}.nominal_model", self.nominal_model)

    def nominal_terms(self, how: str = "state dependent", *, named: bool = True) -> tuple[str, str]:
        """The drift and gain entries of :meth:`information` for a law on the nominal f and G.

        Parameters
        ----------
        how : str
            How the law uses them (default ``"state dependent"``).
        named : bool
            Name the model, ``"the nominal (arm) model's"`` (default), or not, ``"the nominal
            model's"``.

        Returns
        -------
        drift, gain : str
            ``"f(x): the nominal (<model>) model's, <how>"`` and the same for G(x).
        """
        model = f"the nominal ({self.nominal_model}) model's" if named else "the nominal model's"
        return f"f(x): {model}, {how}", f"G(x): {model}, {how}"

    def model_information(
        self,
        bounds: str,
        disturbance: str = "none",
        *,
        how: str = "state dependent",
        named: bool = True,
        reference: str = REFERENCE_READ,
    ) -> ControllerInformation:
        """The :class:`ControllerInformation` of a law on the nominal f(x) and G(x).

        Parameters
        ----------
        bounds, disturbance : str
            The controller's own entries (where its gains come from, what it knows of d).
        how, named : str, bool
            As :meth:`nominal_terms`.
        reference : str
            What it reads of the reference (default y_d, ẏ_d, ÿ_d).

        Returns
        -------
        ControllerInformation
        """
        drift, gain = self.nominal_terms(how, named=named)
        return ControllerInformation(
            drift=drift, gain=gain, bounds=bounds, disturbance=disturbance, reference=reference
        )

    def described_parameters(self) -> dict[str, Any]:
        """The controller's own parameters for :meth:`describe`, as plain values (default
        none; ``nominal_model`` is added by :meth:`describe`)."""
        return {}

    def describe(self) -> dict[str, Any]:
        """``name``, :meth:`described_parameters`, then ``nominal_model`` as
        :attr:`describes_model` says."""
        info: dict[str, Any] = {"name": self.name, **self.described_parameters()}
        rule = self.describes_model
        if rule == "always" or (rule == "unless-paper" and self.nominal_model != "paper"):
            info["nominal_model"] = self.nominal_model
        return info
