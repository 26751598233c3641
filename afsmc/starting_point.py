"""Where the AFSMC's estimates start: θ(0) and w(0), chosen by two parameters.

The paper gives no initial consequents. The AFSMC's default starts from no model of f and a
known control direction: θ(0) = 0 and w_ij(0) ≡ g_ij(nominal, x = 0), so Ĝ(x) = G(0) for
every x at t = 0 (ξ is a partition of unity, eq. 19). Two parameters give it the information
its rivals have, to test what that information is worth:

``initial_gain``
    ``"origin"`` (default): w_ij(0) ≡ g_ij(nominal, x = 0), one rule base for every run.
    ``"measured"``: w_ij(0) ≡ g_ij(nominal, x(0)), the nominal G (eq. 1) at the first measured
    state, so Ĝ(x) = G(q(0)) at t = 0 (G depends on q only). What a model-based controller
    knows at its first sample; it changes from run to run, so its four row values are carried
    in the state z (:data:`afsmc.adaptive_layout.ROWS_MEASURED`), not in the packed ``p``.
    The state x(0) is the one ``initial_state`` receives, i.e. the plant's initial state:
    under measurement noise the first sample the kernel sees differs from it by that
    sample's noise.
``initial_model``
    ``"zero"`` (default): θ(0) = 0, w(0) by ``initial_gain``.
    ``"nominal"``: θ(0), w(0) fitted to the nominal f(x) and G(x) over the operating region
    (:func:`afsmc.nominal_fit.fit_nominal_model`, the fuzzy SMC baseline's fit), with the
    adaptive laws (eqs. 24–25) still on. The fitted consequents lie far outside the paper's
    projection bounds (|θ| ≤ 16, |w| ≤ 1.9), so bounds left at their defaults are raised to the
    fitted maxima (:func:`afsmc.nominal_fit.bound_above`), as the fuzzy SMC does; the projection
    then never binds in practice. ``initial_gain = "measured"`` is refused with it: the fit
    already estimates G at every state of the region.

On a nominal model of another family than the pendulum (``model = "arm"``), G (eq. 1) is that
plant's own (:attr:`afsmc.plants.contract.Plant.drift_and_gain`) and the fit is
:func:`afsmc.nominal_fit.fit_plant_model` over the ranges the plant declares; the pendulum's
path (``model = "paper"``) is unchanged. The design bounds of eq. 26 and of the projection on
such a plant are :func:`plant_design_bounds`: the largest |f_i| and |g_ij| of the plant over
its declared ranges and its scenario family (its first mismatch parameter, the arm's payload
``me``, × :data:`FAMILY_RANGE`), rounded up to two significant digits — the role the paper's
|f|max = 16 and |g|max = 1.9 play for the pendulum (which cover its m1 × 0.5 … 2 family,
max |f| = 11.2, max |g| = 1.5).
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from afsmc.fuzzy import GaussianGrid
from afsmc.nominal_fit import (
    DEFAULT_RIDGE,
    FuzzyModelFit,
    bound_above,
    fit_nominal_model,
    fit_plant_model,
)
from afsmc.plant import PendulumParameters, drift_and_gain
from afsmc.plants.registry import get_plant

__all__ = [
    "FAMILY_RANGE",
    "INITIAL_GAINS",
    "INITIAL_MODELS",
    "StartingPoint",
    "check_start_choice",
    "measured_gain_rows",
    "plant_design_bounds",
    "starting_point",
]

FAMILY_RANGE = (0.5, 2.0)
"""Factors of a plant's first mismatch parameter its design bounds cover (the study's range)."""
INITIAL_GAINS = ("origin", "measured")
"""The values of ``initial_gain`` (the first is the default)."""
INITIAL_MODELS = ("zero", "nominal")
"""The values of ``initial_model`` (the first is the default)."""


def check_start_choice(owner: str, initial_gain: object, initial_model: object) -> None:
    """Raise ``ValueError`` naming the field and value unless the pair is a valid choice.

    Parameters
    ----------
    owner : str
        Prefix of the messages (``"AFSMC"``).
    initial_gain, initial_model : object
        The two parameters as given.

    Raises
    ------
    ValueError
        If either is not one of its values, or ``"measured"`` is paired with ``"nominal"``.
    """
    for field, value, allowed in (
        ("initial_gain", initial_gain, INITIAL_GAINS),
        ("initial_model", initial_model, INITIAL_MODELS),
    ):
        if not isinstance(value, str) or value not in allowed:
            expected = " or ".join(repr(a) for a in allowed)
            raise ValueError(f"{owner}.{field}: got {value!r}, expected {expected}")
    if initial_gain == "measured" and initial_model == "nominal":
        raise ValueError(
            f"{owner}.initial_gain: got 'measured' with initial_model = 'nominal', expected "
            "'origin' (the nominal fit already estimates G at every state)"
        )


@dataclass(frozen=True)
class StartingPoint:
    """The initial consequents a controller packs, and what they came from.

    Attributes
    ----------
    theta0 : ndarray, shape (2, n_rules)
        θ(0).
    w0 : ndarray, shape (2, 2, n_rules)
        w(0); all zero with ``initial_gain = "measured"`` (each run's own rows replace it).
    measured_gain : bool
        True when w(0) is set per run from x(0) (:func:`measured_gain_rows`).
    theta_bound : float
        The projection bound of θ to use (raised to the fit's maximum for ``"nominal"``).
    w_bound : float
        The projection bound of w to use (raised the same way).
    fit : FuzzyModelFit or None
        The nominal fit, for ``initial_model = "nominal"``.
    """

    theta0: np.ndarray
    w0: np.ndarray
    measured_gain: bool
    theta_bound: float
    w_bound: float
    fit: FuzzyModelFit | None = None


def starting_point(
    initial_gain: str,
    initial_model: str,
    grid: GaussianGrid,
    nominal: PendulumParameters,
    bounds: tuple[float, float],
    default_bounds: tuple[float, float],
    model: str = "paper",
) -> StartingPoint:
    """θ(0), w(0) and the projection bounds for a choice of ``initial_gain``, ``initial_model``.

    Parameters
    ----------
    initial_gain : {"origin", "measured"}
    initial_model : {"zero", "nominal"}
        See the module docstring (checked by :func:`check_start_choice`).
    grid : GaussianGrid
        The rule base.
    nominal : PendulumParameters or object with ``as_array()``
        The controller's nominal model's parameters.
    bounds : (float, float)
        The configured (theta_bound, w_bound).
    default_bounds : (float, float)
        Their defaults: a bound equal to its default is raised to the fit's maximum.
    model : str
        The registered plant whose model ``nominal`` parameterises (default the paper's
        pendulum); of another family, its own G and :func:`~afsmc.nominal_fit.fit_plant_model`.

    Returns
    -------
    StartingPoint
    """
    check_start_choice("AFSMC", initial_gain, initial_model)
    n = grid.n_rules
    theta_bound, w_bound = bounds
    pendulum = get_plant(model).family == "pendulum"
    if initial_model == "nominal":
        if pendulum:
            fit = fit_nominal_model(nominal, grid, DEFAULT_RIDGE)
        else:
            packed = tuple(float(v) for v in nominal.as_array())
            fit = fit_plant_model(model, packed, grid, DEFAULT_RIDGE)
        if theta_bound == default_bounds[0]:
            theta_bound = max(theta_bound, bound_above(fit.theta))
        if w_bound == default_bounds[1]:
            w_bound = max(w_bound, bound_above(fit.w))
        return StartingPoint(fit.theta.copy(), fit.w.copy(), False, theta_bound, w_bound, fit)
    theta0 = np.zeros((2, n))
    if initial_gain == "measured":
        return StartingPoint(theta0, np.zeros((2, 2, n)), True, theta_bound, w_bound)
    _, G0 = _gain_model(model)(np.zeros(4), nominal.as_array())
    w0 = np.ascontiguousarray(np.broadcast_to(G0[:, :, None], (2, 2, n)))
    return StartingPoint(theta0, w0, False, theta_bound, w_bound)


def _gain_model(model: str) -> Any:
    """The (f, G) function of plant ``model``: the paper's compiled one for the pendulum."""
    plant = get_plant(model)
    return drift_and_gain if plant.family == "pendulum" else plant.drift_and_gain


def measured_gain_rows(
    x0: np.ndarray, nominal: PendulumParameters, w_bound: float, model: str = "paper"
) -> np.ndarray:
    """(g11, g12, g21, g22) of the nominal G (eq. 1) at the measured x(0): w(0)'s four rows.

    Parameters
    ----------
    x0 : array_like, shape (4,) or (8,)
        The first measured state; its first four values (q1, q2, q̇1, q̇2) are used.
    nominal : PendulumParameters
        The controller's nominal model.
    w_bound : float
        The projection bound M_w: a row beyond it would be clipped at the first update.
    model : str
        The registered plant whose G is evaluated (default the paper's pendulum).

    Returns
    -------
    ndarray, shape (4,)

    Raises
    ------
    ValueError
        If ``x0`` has fewer than 4 values or is not finite, or an entry of G(x(0)) exceeds
        ``w_bound``.
    """
    x = np.asarray(x0, dtype=np.float64).ravel()
    if x.size < 4 or not np.all(np.isfinite(x[:4])):
        raise ValueError(
            f"AFSMC.initial_gain = 'measured': x0 = {x0!r}, expected at least 4 finite "
            "numbers (q1, q2, q1_dot, q2_dot, ...)"
        )
    _, G = _gain_model(model)(np.ascontiguousarray(x[:4]), nominal.as_array())
    rows = np.ascontiguousarray(np.asarray(G).ravel())
    worst = float(np.max(np.abs(rows)))
    if not worst <= w_bound:
        raise ValueError(
            f"AFSMC.initial_gain = 'measured': G(x0) at x0 = {x[:4].tolist()} has an entry of "
            f"size {worst:.4g}, expected ≤ w_bound = {w_bound:.4g} (raise w_bound)"
        )
    return rows


@functools.lru_cache(maxsize=8)
def plant_design_bounds(model: str, points: int = 9) -> tuple[tuple[float, float], np.ndarray]:
    """|f_i|max and |g_ij|max of plant ``model`` over its ranges and scenario family.

    Parameters
    ----------
    model : str
        A registered plant.
    points : int
        Grid points per input over :attr:`~afsmc.plants.contract.Plant.fuzzy_ranges`; the
        family is 7 factors of the plant's first mismatch parameter over :data:`FAMILY_RANGE`.

    Returns
    -------
    f_max : (float, float)
        The largest |f_i|, rounded up by :func:`~afsmc.nominal_fit.bound_above`.
    g_max : ndarray, shape (2, 2)
        The largest |g_ij|, rounded up the same way (read-only).
    """
    plant = get_plant(model)
    axes = [np.linspace(low, high, points) for low, high in plant.fuzzy_ranges]
    states = np.array(list(itertools.product(*axes)))
    f_abs, g_abs = np.zeros(2), np.zeros((2, 2))
    key = plant.mismatch[0]
    for factor in np.linspace(FAMILY_RANGE[0], FAMILY_RANGE[1], 7):
        p = plant.packed({key: float(factor)})
        for x in states:
            f, G = plant.drift_and_gain(np.ascontiguousarray(x), p)
            f_abs = np.maximum(f_abs, np.abs(f))
            g_abs = np.maximum(g_abs, np.abs(np.asarray(G)))
    g_max = np.array([[bound_above(np.array([v])) for v in row] for row in g_abs])
    g_max.flags.writeable = False
    return (bound_above(f_abs[:1]), bound_above(f_abs[1:])), g_max
