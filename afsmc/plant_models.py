"""The built-in compiled models: the paper's pendulum (:mod:`afsmc.plant`), the rigid rod
(:mod:`afsmc.rigid_plant`) and the two-link arm (:mod:`afsmc.plants.arm_model`).

A model is an integer code so that compiled code can branch on it: :class:`PlantModel`, whose
plain-int constants :data:`PAPER` = 0, :data:`RIGID` = 1 and :data:`ARM` = 2 the compiled code
compares against. The simulator integrates a built-in true plant through these functions
(inlined; a plugin plant goes through its own compiled derivative,
:mod:`afsmc.plants.contract`), and a model-based controller evaluates its nominal f, G through
:func:`drift_and_gain_scalar_of`, so any built-in model can be the true plant and any can be a
controller's nominal model. The arm has no further states: its carriage terms are zero.
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np

from afsmc import plant as _paper
from afsmc import rigid_plant as _rigid
from afsmc.plants import arm_model as _arm

__all__ = [
    "ARM",
    "PAPER",
    "PLANT_MODELS",
    "RIGID",
    "PlantModel",
    "acceleration_of",
    "carriage_acceleration_of",
    "centre_of_mass_of",
    "drift_and_gain_of",
    "drift_and_gain_scalar_of",
    "energy_of",
    "model_code",
    "state_acceleration_of",
]


class PlantModel(IntEnum):
    """The plant models; the lower-case member name is the name configs use.

    Parameters
    ----------
    value : int
        A model code: ``PlantModel(2)`` is ``PlantModel.ARM`` (a :class:`ValueError` for an
        int that is no member's; :func:`model_code` maps a config's name to the code).
    names, module, qualname, type, start, boundary : optional
        Those of the :class:`enum.Enum` functional API (which creates an enum): ignored while
        ``names`` is None (its default); a :class:`TypeError` otherwise, since an enum with
        members cannot be extended.
    """

    PAPER = 0
    """The paper's model (:mod:`afsmc.plant`)."""
    RIGID = 1
    """The rigid rod (:mod:`afsmc.rigid_plant`)."""
    ARM = 2
    """The two-link arm (:mod:`afsmc.plants.arm_model`)."""


PAPER = int(PlantModel.PAPER)
"""Code of the paper's model (a plain int: compiled code compares against it)."""
RIGID = int(PlantModel.RIGID)
"""Code of the rigid model."""
ARM = int(PlantModel.ARM)
"""Code of the two-link arm."""
PLANT_MODELS = {model.name.lower(): int(model) for model in PlantModel}
"""Name → code of every plant model."""


def model_code(owner: str, name: object) -> int:
    """The code of the plant model ``name``.

    Parameters
    ----------
    owner : str
        Field named in the error, e.g. ``"smc.nominal_model"``.
    name : str
        ``"paper"``, ``"rigid"`` or ``"arm"``.

    Returns
    -------
    int

    Raises
    ------
    ValueError
        If ``name`` is not a known model.
    """
    if not isinstance(name, str) or name not in PLANT_MODELS:
        raise ValueError(f"{owner}: got {name!r}, expected one of {', '.join(PLANT_MODELS)}")
    return PLANT_MODELS[name]


_jit = numba.njit(cache=True)
_jit_inline = numba.njit(cache=True, inline="always")
"""For the two functions the hot loops call every stage or sample: compiled into their callers
(the RK4 stages, the model-based kernels), which saves a call and lets the compiler hoist the
parameter-only terms out of the loop; the arithmetic, and so every result, is unchanged."""


@_jit
def acceleration_of(
    kind: int,
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    u1: float,
    u2: float,
    d1: float,
    d2: float,
    p: np.ndarray,
) -> tuple:
    """q̈ of model ``kind`` from scalars (allocation-free)."""
    if kind == RIGID:
        return _rigid.acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)
    if kind == ARM:
        return _arm.acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)
    return _paper.acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)


@_jit_inline
def state_acceleration_of(
    kind: int,
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    u1: float,
    u2: float,
    d1: float,
    d2: float,
    p: np.ndarray,
) -> tuple:
    """(q̈1, q̈2, ẍc, ÿc) of model ``kind`` in one pass (allocation-free; 0, 0 for the arm)."""
    if kind == RIGID:
        return _rigid.state_acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)
    if kind == ARM:
        a1, a2 = _arm.acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)
        return a1, a2, 0.0, 0.0
    return _paper.state_acceleration_scalar(q1, q2, qd1, qd2, u1, u2, d1, d2, p)


@_jit
def carriage_acceleration_of(
    kind: int,
    q1: float,
    q2: float,
    qd1: float,
    qd2: float,
    qdd1: float,
    qdd2: float,
    u1: float,
    u2: float,
    p: np.ndarray,
) -> tuple:
    """(ẍc, ÿc) = (u − m1 (Ẍ, Ÿ)) / (m0 + m1) of model ``kind``, given q̈."""
    if kind == RIGID:
        return _rigid.carriage_acceleration_scalar(q1, q2, qd1, qd2, qdd1, qdd2, u1, u2, p)
    return _paper.carriage_acceleration_scalar(q1, q2, qd1, qd2, qdd1, qdd2, u1, u2, p)


@_jit
def centre_of_mass_of(kind: int, q1: float, q2: float, p: np.ndarray) -> tuple:
    """The pendulum's centre of mass (X, Y, Z) relative to the pivot in model ``kind``."""
    if kind == RIGID:
        return _rigid.centre_of_mass_scalar(q1, q2, p)
    return _paper.centre_of_mass_scalar(q1, q2, p)


@_jit
def drift_and_gain_of(kind: int, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f and G (paper eq. 1) of model ``kind`` at x (reads x[0:4])."""
    if kind == RIGID:
        return _rigid.drift_and_gain(x, p)
    if kind == ARM:
        return _arm.drift_and_gain(x, p)
    return _paper.drift_and_gain(x, p)


@_jit_inline
def drift_and_gain_scalar_of(
    kind: int, q1: float, q2: float, qd1: float, qd2: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """(f1, f2, G11, G12, G21, G22) of model ``kind`` from scalars, allocation-free."""
    if kind == RIGID:
        return _rigid.drift_and_gain_scalar(q1, q2, qd1, qd2, p)
    if kind == ARM:
        return _arm.drift_and_gain_scalar(q1, q2, qd1, qd2, p)
    return _paper.drift_and_gain_scalar(q1, q2, qd1, qd2, p)


@_jit
def energy_of(kind: int, x: np.ndarray, p: np.ndarray) -> float:
    """Energy of the reduced system of model ``kind`` (conserved at u = d = 0)."""
    if kind == RIGID:
        return _rigid.energy(x, p)
    if kind == ARM:
        return _arm.kinetic_energy(x, p)
    return _paper.energy(x, p)
