"""The two-link planar manipulator of Slotine & Li (Ex. 9.1–9.2) as a plant (``"arm"``).

State (q1, q2, q̇1, q̇2), joint angles and rates, measured with the study's angle and rate
noise; inputs are the joint torques τ1, τ2 (N m); the disturbance torques add to them. The
equations are in :mod:`afsmc.plants.arm_model`. A run fails when a joint leaves ±π (past its
stops: the reference stays within 0 … π/2). Its reference is Ex. 9.2's,
q_d1 = 30° (1 − cos 2πt), q_d2 = 45° (1 − cos 2πt); a study's mismatch axis scales the payload
``me`` (or any physical parameter).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numba
import numpy as np

from afsmc.plant_models import ARM as ARM_CODE
from afsmc.plants import arm_model
from afsmc.plants.arm_model import ARM_NOMINAL, ArmParameters
from afsmc.plants.contract import DERIVATIVE_SIGNATURE, Plant, StateVariable

__all__ = ["ARM", "arm_derivative"]


@numba.njit(DERIVATIVE_SIGNATURE, cache=True)
def arm_derivative(
    x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray, dx: np.ndarray
) -> int:
    """ẋ = (q̇, H⁻¹(τ + d − C q̇)) (the contract's derivative)."""
    a1, a2 = arm_model.acceleration_scalar(x[0], x[1], x[2], x[3], u[0], u[1], d[0], d[1], p)
    dx[0], dx[1], dx[2], dx[3] = x[2], x[3], a1, a2
    return 0


def _pack(values: Mapping[str, float]) -> np.ndarray:
    return ArmParameters(**values).as_array()


_LIMIT = math.pi
_INF = math.inf

ARM = Plant(
    name="arm",
    description="two-link planar manipulator with a payload (Slotine & Li, Ex. 9.1-9.2)",
    equation="H(q) q̈ + C(q, q̇) q̇ = τ + d (joint angles q = (q1, q2), joint torques τ and "
    "disturbance d in N·m, horizontal plane)",
    states=(
        StateVariable("q1", "rad", "angle", description="shoulder joint angle"),
        StateVariable("q2", "rad", "angle", description="elbow joint angle"),
        StateVariable("q1_dot", "rad/s", "rate"),
        StateVariable("q2_dot", "rad/s", "rate"),
    ),
    inputs=("tau1", "tau2"),
    input_unit="N m",
    parameters={f: float(getattr(ARM_NOMINAL, f)) for f in ArmParameters.__dataclass_fields__},
    pack=_pack,
    derivative=arm_derivative,
    drift_and_gain=arm_model.drift_and_gain,
    lower=(-_LIMIT, -_LIMIT, -_INF, -_INF),
    upper=(_LIMIT, _LIMIT, _INF, _INF),
    limit_cause="arm joint beyond its stop (|q| > pi)",
    reference={
        "amplitude": (math.pi / 6, math.pi / 4),
        "omega": (2 * math.pi, 2 * math.pi),
        "phase": (-math.pi / 2, -math.pi / 2),
        "offset": (math.pi / 6, math.pi / 4),
    },
    fuzzy_ranges=((-0.2, 1.25), (-0.2, 1.75), (-4.0, 4.0), (-6.0, 6.0)),
    model_code=ARM_CODE,
    x0=(0.0, 0.0, 0.0, 0.0),
    mismatch=("me", "Ie", "I1", "m1"),
    citation="Slotine & Li, Applied Nonlinear Control, Ex. 9.1-9.2 (docs/model/arm.md)",
    parameter_docs={
        "m1": ("mass of link 1", "kg"),
        "l1": ("length of link 1", "m"),
        "me": ("mass of link 2 with its payload", "kg"),
        "delta_e": ("angle of the payload's centre of mass, clockwise from link 2", "rad"),
        "I1": ("inertia of link 1 about its centre of mass", "kg m²"),
        "lc1": ("joint 1 to link 1's centre of mass", "m"),
        "Ie": ("inertia of link 2 and payload about their centre of mass", "kg m²"),
        "lce": ("joint 2 to the payload's centre of mass", "m"),
    },
)
"""Slotine & Li's arm (registered as ``"arm"``)."""
