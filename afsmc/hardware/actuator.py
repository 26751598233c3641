"""A real actuator: a first-order lag with a declared bandwidth and a rate limit.

The force (or torque) the plant feels is the actuator's state v, not the controller's command
u. Between samples the command is held (zero-order hold) and v follows

    v̇ = clip((u − v) / τ, −R, R),     τ = 1 / (2π f_a),

f_a the bandwidth in Hz (the −3 dB frequency of the lag) and R the rate limit in the input
unit per second. v starts at 0 (a drive at rest). With u held, the solution is analytic:
while |u − v| > R τ, v slews at R towards u; from then on it decays exponentially, so that
over a step of length s from v₀

    v(s) = v₀ + sgn(e₀) R s                              (s ≤ s₁),
    v(s) = u − sgn(e₀) R τ exp(−(s − s₁) / τ)            (s > s₁),

with e₀ = u − v₀ and s₁ = max(0, (|e₀| − R τ) / R); without a rate limit s₁ = 0 and
v(s) = u − e₀ exp(−s / τ), and without a lag (τ = 0) v slews at R until it reaches u. The
simulator evaluates v(s) exactly at every RK4 stage time (:func:`actuator_output`): the plant
integration stays fourth order because v(t) is continuously differentiable within a step,
and no extra state is integrated numerically. An :class:`Actuator` with an infinite
bandwidth and no rate limit is the ideal actuator (:attr:`Actuator.active` is False) and the
simulator runs its ideal-actuator arithmetic unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.validation import FieldError, is_number

__all__ = ["ACTUATOR_KEYS", "IDEAL_ACTUATOR", "Actuator", "ActuatorError", "actuator_output"]

ACTUATOR_KEYS = ("label", "bandwidth", "rate_limit")
"""The keys of an actuator table in a study config."""


class ActuatorError(FieldError):
    """An actuator field is invalid (:class:`~afsmc.validation.FieldError`: owner, field, value and
    what was expected).

    Parameters
    ----------
    owner : str
        What holds the field, e.g. ``"axes.actuator[1]"`` (the actuator's ``owner``).
    field : str
        The invalid field, e.g. ``"bandwidth"``.
    value : Any
        The value given.
    expected : str
        What the field should have held.
    """


@dataclass(frozen=True)
class Actuator:
    """A first-order actuator with a rate limit (module docstring for the model).

    Parameters
    ----------
    bandwidth : float
        f_a > 0, Hz; ``inf`` (default) for no lag.
    rate_limit : float
        R > 0, the input unit per second (N/s for the pendulum's carriage, N m/s for joints);
        ``inf`` (default) for none.
    label : str, optional
        Name in tables and figures; default :meth:`describe`.
    owner : str
        Prefix of the validation errors (e.g. ``"axes.actuator[1]"``); not part of the value.

    Raises
    ------
    ActuatorError
        If ``bandwidth`` or ``rate_limit`` is not a number > 0 (``inf`` allowed), or the label
        is empty (a :class:`ValueError` naming the field, the value and what was expected).
    """

    bandwidth: float = math.inf
    rate_limit: float = math.inf
    label: str = "ideal"

    def __init__(
        self,
        bandwidth: Any = math.inf,
        rate_limit: Any = math.inf,
        label: str | None = None,
        *,
        owner: str = "actuator",
    ) -> None:
        set_ = object.__setattr__
        for name, value, unit in (
            ("bandwidth", bandwidth, "Hz"),
            ("rate_limit", rate_limit, "input unit/s"),
        ):
            if not (is_number(value) and not math.isnan(value) and value > 0):
                raise ActuatorError(owner, name, value, f"a number > 0 ({unit}; inf for none)")
            set_(self, name, float(value))
        if label is not None and not (isinstance(label, str) and label.strip()):
            raise ActuatorError(owner, "label", label, "a non-empty string")
        set_(self, "label", label if label is not None else self.describe())

    @property
    def active(self) -> bool:
        """True when the actuator lags or is rate limited (else the ideal path runs)."""
        return math.isfinite(self.bandwidth) or math.isfinite(self.rate_limit)

    @property
    def time_constant(self) -> float:
        """τ = 1 / (2π f_a), s (0 without a lag)."""
        return 1.0 / (2.0 * math.pi * self.bandwidth) if math.isfinite(self.bandwidth) else 0.0

    def describe(self) -> str:
        """The actuator in words, e.g. ``"50 Hz, 2000/s"``, ``"50 Hz"``; ``"ideal"``."""
        if not self.active:
            return "ideal"
        parts = []
        if math.isfinite(self.bandwidth):
            parts.append(f"{self.bandwidth:g} Hz")
        if math.isfinite(self.rate_limit):
            parts.append(f"{self.rate_limit:g}/s")
        return ", ".join(parts)

    def as_array(self) -> np.ndarray:
        """The packed vector (τ, R) the simulator reads (R = inf without a rate limit)."""
        return np.array([self.time_constant, self.rate_limit], dtype=np.float64)

    def columns(self) -> dict[str, Any]:
        """The metrics-table columns of this actuator: its label, bandwidth and rate limit."""
        return {
            "actuator": self.label,
            "actuator_bandwidth": self.bandwidth,
            "actuator_rate_limit": self.rate_limit,
        }

    def spec(self) -> dict[str, Any]:
        """The actuator as plain JSON data (the run-id spec, the manifest; ``inf`` as a string)."""
        return {
            "label": self.label,
            "bandwidth": _json_number(self.bandwidth),
            "rate_limit": _json_number(self.rate_limit),
        }

    def step_response(self, t: Any, command: float) -> np.ndarray:
        """v(t) from v(0) = 0 under a constant ``command``: the analytic form the loop uses.

        Parameters
        ----------
        t : array_like
            Times ≥ 0, s.
        command : float
            The held command u.

        Returns
        -------
        ndarray
            v at ``t``, the shape of ``t``.
        """
        tau, rate = self.as_array()
        times = np.asarray(t, dtype=np.float64)
        return np.vectorize(lambda s: actuator_output(0.0, command, tau, rate, float(s)))(times)


def _json_number(value: float) -> float | str:
    return value if math.isfinite(value) else "inf"


IDEAL_ACTUATOR = Actuator(label="ideal")
"""The ideal actuator: the plant feels the held command (the default of every scenario)."""


@numba.njit(cache=True, inline="always")
def actuator_output(v0: float, u: float, tau: float, rate: float, s: float) -> float:
    """v(s) of the rate-limited first-order lag from v₀ under the held command u (exact).

    ``tau`` is τ (0: no lag) and ``rate`` is R (``inf``: no limit); module docstring.
    """
    e0 = u - v0
    if e0 == 0.0:
        return u
    sign = 1.0 if e0 > 0.0 else -1.0
    knee = rate * tau  # below this error the lag is slower than the limit
    slew = (abs(e0) - knee) / rate if math.isfinite(rate) else 0.0
    if slew > 0.0:
        if s <= slew:
            return v0 + sign * rate * s
        if tau == 0.0:
            return u
        return u - sign * knee * math.exp(-(s - slew) / tau)
    if tau == 0.0:
        return u
    return u - e0 * math.exp(-s / tau)
