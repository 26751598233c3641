"""Lin & Chen's adaptive fuzzy sliding mode controller on the 2-D inverted pendulum.

Plant model (:mod:`afsmc.plant`), fuzzy basis (:mod:`afsmc.fuzzy`), sliding surface and
sliding-mode terms (:mod:`afsmc.sliding`), the controller contract (:mod:`afsmc.controller`),
what a controller declares it is given (:mod:`afsmc.information`), controllers in plain
Python (:mod:`afsmc.python_controller`), the registry of controllers
(:mod:`afsmc.registry`), the contract checks (:mod:`afsmc.checks`) and the AFSMC itself
(:mod:`afsmc.adaptive`).
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from afsmc.adaptive import AdaptiveFuzzySlidingMode, AFSMCParameters, afsmc_kernel
from afsmc.checks import check_controller
from afsmc.controller import Controller, ControllerStep
from afsmc.fuzzy import PAPER_GRID, GaussianGrid, fit_least_squares, fuzzy_basis
from afsmc.information import ControllerInformation
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.python_controller import PythonController
from afsmc.registry import (
    available_controllers,
    controller_origin,
    make_controller,
    register_controller,
)

__all__ = [
    "NOMINAL",
    "PAPER_GRID",
    "AFSMCParameters",
    "AdaptiveFuzzySlidingMode",
    "Controller",
    "ControllerInformation",
    "ControllerStep",
    "GaussianGrid",
    "PendulumParameters",
    "PythonController",
    "afsmc_kernel",
    "available_controllers",
    "check_controller",
    "controller_origin",
    "fit_least_squares",
    "fuzzy_basis",
    "make_controller",
    "register_controller",
]
