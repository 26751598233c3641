"""A 2-DOF helicopter as an afsmc-study plant plugin, with a PD controller for it.

The plant (registered as ``helicopter``) is the Quanser 2-DOF helicopter's nonlinear model
(Quanser Inc., *2 DOF Helicopter — Reference Manual / User Manual*, "Modeling"; the same form is
used by e.g. Sharma & Pfeiffer, "Comparison of control strategies for a 2-DOF helicopter",
SIMS 2017): a body on a pitch axis θ (nose up positive, 0 horizontal) that turns about a
vertical yaw axis ψ, driven by a front (pitch) and a back (yaw) rotor with voltages V_p, V_y,

    (J_p + m l²) θ̈ = K_pp V_p + K_py V_y − m g l cos θ − B_p θ̇ − m l² sin θ cos θ ψ̇²
    (J_y + m l² cos² θ) ψ̈ = K_yp V_p + K_yy V_y − B_y ψ̇ + 2 m l² sin θ cos θ ψ̇ θ̇

State x = (θ, ψ, θ̇, ψ̇), inputs u = (V_p, V_y) in V. In the controller form of the study,
q̈ = f(x) + G(x) u + H(q)⁻¹ d with H = diag(J_p + m l², J_y + m l² cos² θ),

    f = H⁻¹ (−m g l cos θ − B_p θ̇ − m l² sθ cθ ψ̇²,  −B_y ψ̇ + 2 m l² sθ cθ ψ̇ θ̇)
    G = H⁻¹ [[K_pp, K_py], [K_yp, K_yy]],

G is not symmetric (the rotors' cross torques K_py ≠ K_yp, and the rows are scaled by different
inertias), and f is not zero at rest: gravity pulls the nose down (holding θ = 0 with the yaw
at rest takes V_p ≈ 12.5 V and V_y ≈ −3.8 V, the yaw rotor cancelling the pitch rotor's yaw
torque). The disturbance torques d (N m) act on the two axes.

The parameter values are those of Quanser's manual (Table "2 DOF Helicopter model
parameters"): illustrative of one laboratory rig, not identified here.

The package also holds a controller, ``heli-pd`` (:class:`HelicopterPD`): PD on the tracking
error with the reference's acceleration and the gravity torque fed forward through the nominal
input matrix, u = G₀(x)⁻¹ (ÿ_d + Kd ė + Kp e − f_g(x)), f_g = (−m g l cos θ / H11, 0). It uses
the helicopter's model, so it declares ``plant_family = "helicopter"``: a study runs it on
helicopters only. Damping and the Coriolis terms are left to the PD.

Both register through entry points in this package's ``pyproject.toml``: the plant under
``afsmc_study.plants``, the controller under ``afsmc_study.controllers``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numba
import numpy as np

from afsmc.controller import STATUS_OK, STATUS_SINGULAR_GAIN, Controller
from afsmc.plants.contract import DERIVATIVE_SIGNATURE, Plant, StateVariable
from afsmc.registry import split_overrides

__all__ = [
    "HELICOPTER",
    "HELICOPTER_PARAMETERS",
    "HelicopterPD",
    "derivative",
    "drift_and_gain",
    "drift_and_gain_scalar",
    "make_heli_pd",
    "pack",
]

HELICOPTER_PARAMETERS: dict[str, float] = {
    "J_p": 0.0384,  # kg m², moment of inertia about the pitch axis (Quanser's J_eq,p)
    "J_y": 0.0432,  # kg m², moment of inertia about the yaw axis (J_eq,y)
    "m": 1.3872,  # kg, total moving mass (m_heli)
    "l": 0.186,  # m, pitch axis to the centre of mass along the body (l_cm)
    "g": 9.81,  # m/s²
    "K_pp": 0.204,  # N m/V, pitch torque of the pitch rotor
    "K_py": 0.0068,  # N m/V, pitch torque of the yaw rotor
    "K_yp": 0.0219,  # N m/V, yaw torque of the pitch rotor
    "K_yy": 0.072,  # N m/V, yaw torque of the yaw rotor
    "B_p": 0.800,  # N m s/rad, viscous damping about the pitch axis
    "B_y": 0.318,  # N m s/rad, viscous damping about the yaw axis
}
"""Nominal values, Quanser's manual (illustrative)."""

_ORDER = tuple(HELICOPTER_PARAMETERS)
"""The packed vector's order: p[i] is the parameter _ORDER[i]."""


def pack(values: Mapping[str, float]) -> np.ndarray:
    """The packed float64 vector (:data:`_ORDER`) of the physical ``values``.

    Raises
    ------
    ValueError
        If a parameter is missing or unknown, or not finite, or not > 0 (``g`` and the cross
        terms K_py, K_yp excepted).
    """
    missing, unknown = set(_ORDER) - set(values), set(values) - set(_ORDER)
    if missing or unknown:
        raise ValueError(
            f"helicopter parameters: missing {sorted(missing)}, unknown {sorted(unknown)}"
        )
    out = np.array([float(values[k]) for k in _ORDER], dtype=np.float64)
    for key, value in zip(_ORDER, out, strict=True):
        positive = key not in ("g", "K_py", "K_yp")
        if not math.isfinite(value) or (positive and value <= 0):
            raise ValueError(f"helicopter parameter {key}: got {value!r}, expected > 0")
    return out


@numba.njit(cache=True, inline="always")
def drift_and_gain_scalar(
    th: float, th_dot: float, psi_dot: float, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """(f1, f2, G11, G12, G21, G22) at pitch θ and rates θ̇, ψ̇, allocation-free."""
    J_p, J_y, m, l, g = p[0], p[1], p[2], p[3], p[4]
    K_pp, K_py, K_yp, K_yy, B_p, B_y = p[5], p[6], p[7], p[8], p[9], p[10]
    s, c = math.sin(th), math.cos(th)
    ml2 = m * l * l
    h1 = J_p + ml2
    h2 = J_y + ml2 * c * c
    f1 = (-m * g * l * c - B_p * th_dot - ml2 * s * c * psi_dot * psi_dot) / h1
    f2 = (-B_y * psi_dot + 2.0 * ml2 * s * c * psi_dot * th_dot) / h2
    return f1, f2, K_pp / h1, K_py / h1, K_yp / h2, K_yy / h2


@numba.njit(DERIVATIVE_SIGNATURE, cache=True)
def derivative(x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray, dx: np.ndarray) -> int:
    """ẋ = (θ̇, ψ̇, f + G u + H⁻¹ d): the contract's derivative, written into ``dx``."""
    f1, f2, g11, g12, g21, g22 = drift_and_gain_scalar(x[0], x[2], x[3], p)
    # H⁻¹ d with H = diag(J_p + m l², J_y + m l² cos²θ)
    ml2c2 = p[2] * p[3] * p[3] * math.cos(x[0]) ** 2
    h1 = p[0] + p[2] * p[3] * p[3]
    h2 = p[1] + ml2c2
    dx[0] = x[2]
    dx[1] = x[3]
    dx[2] = f1 + g11 * u[0] + g12 * u[1] + d[0] / h1
    dx[3] = f2 + g21 * u[0] + g22 * u[1] + d[1] / h2
    return 0


def drift_and_gain(x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """f of shape (2,) and G of shape (2, 2) at x = (θ, ψ, θ̇, ψ̇) (the contract's form)."""
    f1, f2, g11, g12, g21, g22 = drift_and_gain_scalar(float(x[0]), float(x[2]), float(x[3]), p)
    return np.array([f1, f2]), np.array([[g11, g12], [g21, g22]])


_PITCH_STOP = 0.75
"""|θ| beyond 0.75 rad (43°): past the rig's mechanical stops (±40.5°)."""

HELICOPTER = Plant(
    name="helicopter",
    description="2-DOF helicopter, pitch and yaw driven by two rotors (Quanser-like model)",
    equation="(J_p + m l²) θ̈ = K_pp V_p + K_py V_y − m g l cos θ − B_p θ̇ − m l² sθ cθ ψ̇², "
    "(J_y + m l² cos²θ) ψ̈ = K_yp V_p + K_yy V_y − B_y ψ̇ + 2 m l² sθ cθ θ̇ ψ̇ (+ d on each axis)",
    states=(
        StateVariable("pitch", "rad", "angle", description="pitch θ, nose up, 0 horizontal"),
        StateVariable("yaw", "rad", "angle", description="yaw ψ about the vertical axis"),
        StateVariable("pitch_dot", "rad/s", "rate"),
        StateVariable("yaw_dot", "rad/s", "rate"),
    ),
    inputs=("V_p", "V_y"),
    input_unit="V",
    parameters=HELICOPTER_PARAMETERS,
    pack=pack,
    derivative=derivative,
    drift_and_gain=drift_and_gain,
    lower=(-_PITCH_STOP, -math.inf, -math.inf, -math.inf),
    upper=(_PITCH_STOP, math.inf, math.inf, math.inf),
    limit_cause="helicopter pitch beyond its stops (|pitch| > 0.75 rad)",
    # θ_d = 0.1 − 0.2 cos t (−0.1 … 0.3 rad), ψ_d = 0.5 − 0.5 cos 0.5 t (0 … 1 rad): hovering
    # nose up around 6°, well off the rest on the lower stop, and slewing 57° in yaw
    reference={
        "amplitude": (0.2, 0.5),
        "omega": (1.0, 0.5),
        "phase": (-math.pi / 2, -math.pi / 2),
        "offset": (0.1, 0.5),
    },
    fuzzy_ranges=((-0.75, 0.75), (-0.5, 1.5), (-2.0, 2.0), (-2.0, 2.0)),
    family="helicopter",
    model_code=None,
    x0=(-0.6, 0.0, 0.0, 0.0),
    mismatch=("J_p", "J_y", "m", "l", "K_pp", "K_py", "K_yp", "K_yy", "B_p", "B_y"),
    citation="Quanser Inc., 2 DOF Helicopter Reference Manual (model and Table 2 parameters); "
    "values illustrative",
    parameter_docs={
        "J_p": ("moment of inertia about the pitch axis", "kg m²"),
        "J_y": ("moment of inertia about the yaw axis", "kg m²"),
        "m": ("total moving mass", "kg"),
        "l": ("pitch axis to the centre of mass", "m"),
        "g": ("gravitational acceleration", "m/s²"),
        "K_pp": ("pitch torque per volt of the pitch rotor", "N m/V"),
        "K_py": ("pitch torque per volt of the yaw rotor", "N m/V"),
        "K_yp": ("yaw torque per volt of the pitch rotor", "N m/V"),
        "K_yy": ("yaw torque per volt of the yaw rotor", "N m/V"),
        "B_p": ("viscous damping about the pitch axis", "N m s/rad"),
        "B_y": ("viscous damping about the yaw axis", "N m s/rad"),
    },
)
"""The 2-DOF helicopter (registered as ``"helicopter"``)."""


# --- the controller ---------------------------------------------------------------------------

DEFAULT_KP = (100.0, 100.0)
"""Kp per axis, 1/s² (with Kd: a double pole at −10 rad/s per axis, damping aside)."""
DEFAULT_KD = (20.0, 20.0)
"""Kd per axis, 1/s."""
_N_GAINS = 4


@numba.njit(cache=True)
def heli_pd_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    """u = G₀⁻¹ (ÿ_d + Kd ė + Kp e − f_g); p = (Kp1, Kp2, Kd1, Kd2, helicopter's packed p)."""
    m = p[_N_GAINS:]
    J_p, mass, l, g = m[0], m[2], m[3], m[4]
    _, _, g11, g12, g21, g22 = drift_and_gain_scalar(x[0], x[2], x[3], m)
    gravity = -mass * g * l * math.cos(x[0]) / (J_p + mass * l * l)
    v0 = r[4] + p[2] * (r[2] - x[2]) + p[0] * (r[0] - x[0]) - gravity
    v1 = r[5] + p[3] * (r[3] - x[3]) + p[1] * (r[1] - x[1])
    det = g11 * g22 - g12 * g21
    diag[0] = np.nan
    diag[1] = np.nan
    diag[2] = 0.0
    diag[3] = 0.0
    if abs(det) < 1e-12:
        u[0] = 0.0
        u[1] = 0.0
        return STATUS_SINGULAR_GAIN
    u[0] = (g22 * v0 - g12 * v1) / det
    u[1] = (g11 * v1 - g21 * v0) / det
    return STATUS_OK


def _pair(owner: str, label: str, value: Any) -> tuple[float, float]:
    values = value if isinstance(value, (list, tuple)) else (value, value)
    ok = len(values) == 2 and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) and v > 0
        for v in values
    )
    if not ok:
        raise ValueError(f"{owner}.{label}: got {value!r}, expected one or two numbers > 0")
    return float(values[0]), float(values[1])


class HelicopterPD(Controller):
    """PD with gravity and reference-acceleration feedforward through the nominal G (module
    docstring).

    Parameters
    ----------
    Kp, Kd : float or pair of float
        Gains per axis (pitch, yaw); one number sets both.
    nominal : object with ``as_array()``, optional
        The helicopter's packed parameters the controller assumes (default the nominal).
    name : str
        Registry name carried into results.
    """

    kernel = staticmethod(heli_pd_kernel)
    plant_family = "helicopter"

    def __init__(
        self,
        Kp: Any = DEFAULT_KP,
        Kd: Any = DEFAULT_KD,
        nominal: Any = None,
        name: str = "heli-pd",
    ) -> None:
        self.Kp, self.Kd = _pair(name, "Kp", Kp), _pair(name, "Kd", Kd)
        self.name = name
        model = HELICOPTER.packed() if nominal is None else np.asarray(nominal.as_array())
        if model.shape != (len(_ORDER),):
            raise TypeError(f"{name}.nominal: got {nominal!r}, expected helicopter parameters")
        self._packed = np.ascontiguousarray(np.concatenate([self.Kp, self.Kd, model]))

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(0)

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "Kp": list(self.Kp), "Kd": list(self.Kd)}


def make_heli_pd(**overrides: Any) -> HelicopterPD:
    """Factory ``heli-pd``: ``Kp``, ``Kd`` (one number or [pitch, yaw]), ``nominal``, ``name``."""
    # no nominal given: None, i.e. the helicopter's declared parameters (not the pendulum's)
    nominal, name, params = split_overrides("heli-pd", overrides, ("Kp", "Kd"), None)
    return HelicopterPD(**params, nominal=nominal, name=name)
