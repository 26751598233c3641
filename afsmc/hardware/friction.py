"""Joint friction, viscous and Coulomb, on a plant's two generalised coordinates.

The friction force on coordinate i is

    τ_f,i = −b_i q̇_i − c_i tanh(q̇_i / w),

b_i ≥ 0 the viscous coefficient, c_i ≥ 0 the Coulomb level and w > 0 a smoothing velocity in
the coordinates' rate unit. The tanh is a smooth stand-in for c_i sign(q̇_i): it equals it to
within c_i (1 − tanh 3) ≈ 0.5 % c_i once |q̇_i| ≥ 3 w, and it is smooth (so RK4's stages stay a
valid fourth-order integration, which a discontinuous sign would not be), at the price of a
stiff slope c_i / w through q̇_i = 0 instead of sticking (no static friction, no Stribeck
dip). The force opposes the motion, τ_f,i q̇_i ≤ 0, and is bounded,
|τ_f,i| ≤ b_i |q̇_i| + c_i.

On a plant with a carriage (the pendulums' XY table) the carriage may have friction too,
F_f = −b_c v − c_c tanh(v / w) on each axis's speed v (b_c in N s/m, c_c in N, the same
smoothing w in m/s). It is a force on the carriage, the channel the input force u acts in, so
the simulator adds it to u (the force the carriage and pendulum feel is u + F_f).

The joint friction is a generalised force in the disturbance channel of the plant contract,
q̈ = f(x) + G(x) u + H(q)⁻¹ (d + τ_f), evaluated by the simulator from the TRUE state at every
RK4 stage (physics, not the measurement). A :class:`Friction` with every coefficient zero, the
joints' (viscous and Coulomb) and the carriage's, is no friction (:attr:`Friction.active` is
False): the simulator then runs its frictionless arithmetic unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.validation import FieldError, is_number

__all__ = [
    "DEFAULT_WIDTH",
    "FRICTION_KEYS",
    "NO_FRICTION",
    "Friction",
    "FrictionError",
    "friction_torque",
]

DEFAULT_WIDTH = 0.01
"""Default smoothing velocity w of the Coulomb part, in the coordinates' rate unit (rad/s)."""
FRICTION_KEYS = ("label", "viscous", "coulomb", "width", "carriage_viscous", "carriage_coulomb")
"""The keys of a friction table in a study config."""


class FrictionError(FieldError):
    """A friction field is invalid (:class:`~afsmc.validation.FieldError`: owner, field, value and
    what was expected).

    Parameters
    ----------
    owner : str
        What holds the field, e.g. ``"axes.friction[1]"`` (the friction's ``owner``).
    field : str
        The invalid field, e.g. ``"coulomb"``.
    value : Any
        The value given.
    expected : str
        What the field should have held.
    """


def _pair(owner: str, field: str, value: Any, unit: str) -> tuple[float, float]:
    """A number or two numbers ≥ 0, as a pair of floats (one number: on both coordinates)."""
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
    ok = len(items) in (1, 2) and all(
        is_number(item) and math.isfinite(item) and item >= 0 for item in items
    )
    if not ok:
        raise FrictionError(
            owner, field, value, f"numbers ≥ 0 ({unit}; one, or one per coordinate)"
        )
    if len(items) == 1:
        items = items * 2
    return float(items[0]), float(items[1])


@dataclass(frozen=True)
class Friction:
    """Viscous and Coulomb friction on the two coordinates (module docstring for the model).

    Parameters
    ----------
    viscous : float or pair of float
        b = (b1, b2) ≥ 0, in the input unit per rate unit (N m s/rad for joints); one number
        applies to both coordinates. Default 0.
    coulomb : float or pair of float
        c = (c1, c2) ≥ 0, in the input unit (N m for joints); one number applies to both.
        Default 0.
    width : float
        Smoothing velocity w > 0 of tanh(q̇ / w), in the coordinates' rate unit (default
        :data:`DEFAULT_WIDTH`).
    label : str, optional
        Name in tables and figures; default :meth:`describe`.
    carriage_viscous : float
        b_c ≥ 0 of the carriage's viscous friction on each axis, N s/m (default 0); for a plant
        with a carriage only.
    carriage_coulomb : float
        c_c ≥ 0 of the carriage's Coulomb friction on each axis, N (default 0), smoothed by the
        same ``width`` (m/s on the carriage).
    owner : str
        Prefix of the validation errors (e.g. ``"axes.friction[1]"``); not part of the value.

    Raises
    ------
    FrictionError
        If a joint coefficient is not one or two finite numbers ≥ 0, a carriage coefficient
        not a finite number ≥ 0, ``width`` not a finite number > 0 or the label empty (a
        :class:`ValueError` naming the field, the value and what was expected).
    """

    viscous: tuple[float, float] = (0.0, 0.0)
    coulomb: tuple[float, float] = (0.0, 0.0)
    width: float = DEFAULT_WIDTH
    label: str = "none"
    carriage_viscous: float = 0.0
    carriage_coulomb: float = 0.0

    def __init__(
        self,
        viscous: Any = 0.0,
        coulomb: Any = 0.0,
        width: Any = DEFAULT_WIDTH,
        label: str | None = None,
        *,
        carriage_viscous: Any = 0.0,
        carriage_coulomb: Any = 0.0,
        owner: str = "friction",
    ) -> None:
        set_ = object.__setattr__
        set_(self, "viscous", _pair(owner, "viscous", viscous, "input unit per rate unit"))
        set_(self, "coulomb", _pair(owner, "coulomb", coulomb, "input unit"))
        for name, value, unit in (
            ("carriage_viscous", carriage_viscous, "N s/m"),
            ("carriage_coulomb", carriage_coulomb, "N"),
        ):
            if not (is_number(value) and math.isfinite(value) and value >= 0):
                raise FrictionError(owner, name, value, f"a number ≥ 0 ({unit})")
            set_(self, name, float(value))
        if not (is_number(width) and math.isfinite(width) and width > 0):
            raise FrictionError(owner, "width", width, "a number > 0 (the rates' unit)")
        set_(self, "width", float(width))
        if label is not None and not (isinstance(label, str) and label.strip()):
            raise FrictionError(owner, "label", label, "a non-empty string")
        set_(self, "label", label if label is not None else self.describe())

    @property
    def active(self) -> bool:
        """True when a coefficient is nonzero (else the simulator's frictionless path runs)."""
        return self.on_joints or self.on_carriage

    @property
    def on_joints(self) -> bool:
        """True when a joint coefficient is nonzero."""
        return any(v > 0 for v in (*self.viscous, *self.coulomb))

    @property
    def on_carriage(self) -> bool:
        """True when a carriage coefficient is nonzero (a plant with a carriage only)."""
        return self.carriage_viscous > 0 or self.carriage_coulomb > 0

    def describe(self) -> str:
        """The coefficients in words, e.g. ``"b (2, 0.6), c (5, 2), w 0.01"``; ``"none"``."""
        if not self.active:
            return "none"
        b, c = self.viscous, self.coulomb
        parts = []
        if self.on_joints:
            parts.append(f"b ({b[0]:g}, {b[1]:g}), c ({c[0]:g}, {c[1]:g})")
        if self.on_carriage:
            parts.append(f"carriage b {self.carriage_viscous:g}, c {self.carriage_coulomb:g}")
        return ", ".join([*parts, f"w {self.width:g}"])

    def as_array(self) -> np.ndarray:
        """The packed vector (b1, b2, c1, c2, w, b_c, c_c) the simulator reads."""
        return np.array(
            [
                *self.viscous,
                *self.coulomb,
                self.width,
                self.carriage_viscous,
                self.carriage_coulomb,
            ],
            dtype=np.float64,
        )

    def columns(self) -> dict[str, Any]:
        """The metrics-table columns of this friction: its label and every number of
        :meth:`as_array` (the joints' coefficients per coordinate, the width, the carriage's)."""
        return {
            "friction": self.label,
            "viscous1": self.viscous[0],
            "viscous2": self.viscous[1],
            "coulomb1": self.coulomb[0],
            "coulomb2": self.coulomb[1],
            "friction_width": self.width,
            "carriage_viscous": self.carriage_viscous,
            "carriage_coulomb": self.carriage_coulomb,
        }

    def spec(self) -> dict[str, Any]:
        """The friction as plain JSON data (the run-id spec, the manifest); the carriage
        coefficients only when set, so a joint friction's spec is what it was before them."""
        spec: dict[str, Any] = {
            "label": self.label,
            "viscous": list(self.viscous),
            "coulomb": list(self.coulomb),
            "width": self.width,
        }
        if self.on_carriage:
            spec["carriage_viscous"] = self.carriage_viscous
            spec["carriage_coulomb"] = self.carriage_coulomb
        return spec

    def torque(self, qdot: Any) -> np.ndarray:
        """τ_f at the rates ``qdot`` (shape (..., 2)), the formula the simulator evaluates.

        Parameters
        ----------
        qdot : array_like
            Rates (q̇1, q̇2), the last axis of length 2.

        Returns
        -------
        ndarray
            −b q̇ − c tanh(q̇ / w), the shape of ``qdot``.
        """
        rates = np.asarray(qdot, dtype=np.float64)
        b, c = np.array(self.viscous), np.array(self.coulomb)
        return -b * rates - c * np.tanh(rates / self.width)

    def carriage_force(self, speed: Any) -> np.ndarray:
        """F_f at the carriage speeds ``speed`` (any shape), the formula the simulator adds to u.

        Parameters
        ----------
        speed : array_like
            Carriage speeds, m/s.

        Returns
        -------
        ndarray
            −b_c v − c_c tanh(v / w), the shape of ``speed``.
        """
        v = np.asarray(speed, dtype=np.float64)
        return -self.carriage_viscous * v - self.carriage_coulomb * np.tanh(v / self.width)


NO_FRICTION = Friction(label="none")
"""No friction: the default of every scenario (the frictionless simulator path)."""


@numba.njit(cache=True, inline="always")
def friction_torque(qdot: float, b: float, c: float, w: float) -> float:
    """τ_f = −b q̇ − c tanh(q̇ / w) on one coordinate (the simulator's compiled form)."""
    return -b * qdot - c * math.tanh(qdot / w)
