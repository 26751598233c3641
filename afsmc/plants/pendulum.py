"""The 2-D inverted pendulum on an XY carriage, as two plants: the paper's §6 model
(``"paper"``, :mod:`afsmc.plant`) and the uniform rigid rod (``"rigid"``,
:mod:`afsmc.rigid_plant`).

State (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc): the angles and rates (measured with the study's
angle and rate noise), then the carriage position and speed (measured exactly: an XY table's
encoders are far finer than a pendulum's angle sensing). Inputs are the carriage forces
u1, u2 (N); the disturbance torques act on the angles. A run fails when an angle passes π/2
(the pendulum fell) or the carriage leaves its track. A controller's nominal model on either
plant is the paper's (the rigid rod is the true plant a controller does not know).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numba
import numpy as np

from afsmc import plant as _paper
from afsmc import rigid_plant as _rigid
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_models import PAPER, RIGID
from afsmc.plants.contract import DERIVATIVE_SIGNATURE, Plant, StateVariable

__all__ = ["PAPER_PLANT", "PENDULUM_STATES", "RIGID_PLANT"]

PENDULUM_STATES = (
    StateVariable("q1", "rad", "angle", description="pendulum angle about the Y axis"),
    StateVariable("q2", "rad", "angle", description="pendulum angle about the X axis"),
    StateVariable("q1_dot", "rad/s", "rate"),
    StateVariable("q2_dot", "rad/s", "rate"),
    StateVariable("xc", "m", description="carriage position along X"),
    StateVariable("yc", "m", description="carriage position along Y"),
    StateVariable("xc_dot", "m/s"),
    StateVariable("yc_dot", "m/s"),
)
"""The pendulum's state layout."""


@numba.njit(DERIVATIVE_SIGNATURE, cache=True)
def paper_derivative(
    x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray, dx: np.ndarray
) -> int:
    """ẋ of the paper's model with its carriage (the contract's derivative)."""
    a1, a2, ax, ay = _paper.state_acceleration_scalar(
        x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p
    )
    dx[0], dx[1], dx[2], dx[3] = x[2], x[3], a1, a2
    dx[4], dx[5], dx[6], dx[7] = x[6], x[7], ax, ay
    return 0


@numba.njit(DERIVATIVE_SIGNATURE, cache=True)
def rigid_derivative(
    x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray, dx: np.ndarray
) -> int:
    """ẋ of the rigid rod with its carriage (the contract's derivative)."""
    a1, a2, ax, ay = _rigid.state_acceleration_scalar(
        x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p
    )
    dx[0], dx[1], dx[2], dx[3] = x[2], x[3], a1, a2
    dx[4], dx[5], dx[6], dx[7] = x[6], x[7], ax, ay
    return 0


def _pack(values: Mapping[str, float]) -> np.ndarray:
    return PendulumParameters(**values).as_array()


def _nominal_values() -> dict[str, float]:
    return {"m0": NOMINAL.m0, "m1": NOMINAL.m1, "l": NOMINAL.l, "g": NOMINAL.g}


_FELL = math.pi / 2
_INF = math.inf
_COMMON = dict(
    equation="H(q) q̈ + C(q, q̇) + Z(q) = N(q) u + d (angles q = (q1, q2), carriage forces u in N, "
    "torque disturbance d in N·m)",
    states=PENDULUM_STATES,
    inputs=("u1", "u2"),
    input_unit="N",
    parameters=_nominal_values(),
    pack=_pack,
    lower=(-_FELL, -_FELL) + (-_INF,) * 6,
    upper=(_FELL, _FELL) + (_INF,) * 6,
    limit_cause="pendulum angle beyond pi/2 (fell)",
    reference={
        "amplitude": (math.pi / 15, math.pi / 10),
        "omega": (1.0, 1.0),
        "phase": (0.0, math.pi / 2),
        "offset": (0.0, 0.0),
    },
    fuzzy_ranges=((-0.6, 0.6), (-0.6, 0.6), (-2.0, 2.0), (-2.0, 2.0)),
    track_states=(4, 5),
    nominal_model="paper",
    family="pendulum",
    x0=(0.2, 0.2, 0.0, 0.0),
    mismatch=("m0", "m1", "l"),
    citation="Lin & Chen, §6 (equations rederived: docs/model/plant.md)",
    parameter_docs={
        "m0": ("carriage mass", "kg"),
        "m1": ("pendulum mass", "kg"),
        "l": ("pivot to pendulum centre of mass", "m"),
        "g": ("gravitational acceleration", "m/s²"),
    },
)

PAPER_PLANT = Plant(
    name="paper",
    description="2-D inverted pendulum on an XY carriage, the paper's §6 model",
    derivative=paper_derivative,
    drift_and_gain=_paper.drift_and_gain,
    model_code=PAPER,
    **_COMMON,  # type: ignore[arg-type]
)
"""The paper's pendulum (registered as ``"paper"``)."""

RIGID_PLANT = Plant(
    name="rigid",
    description="2-D inverted pendulum on an XY carriage, a uniform thin rigid rod",
    derivative=rigid_derivative,
    drift_and_gain=_rigid.drift_and_gain,
    model_code=RIGID,
    **_COMMON,  # type: ignore[arg-type]
)
"""The rigid-rod pendulum (registered as ``"rigid"``); controllers assume the paper's model."""
