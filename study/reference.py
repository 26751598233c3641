"""Reference trajectories: sinusoids per output, with exact derivatives (paper §6).

The paper prints q_d1 = (π/15) sin t and q_d2 = (π/15) cos t + (π/30) cos t, which is
(π/10) cos t. :data:`PAPER_REFERENCE` keeps the printed one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from afsmc.layout import ParameterLayout

__all__ = ["PAPER_REFERENCE", "REFERENCE_LAYOUT", "SinusoidalReference", "evaluate_reference"]

REFERENCE_LAYOUT = ParameterLayout(
    "reference", (("amplitude", 2), ("omega", 2), ("phase", 2), ("offset", 2))
)
"""The packed reference vector (A1, A2, ω1, ω2, φ1, φ2, c1, c2) of :func:`evaluate_reference`."""
_AMPLITUDE, _OMEGA, _PHASE, _OFFSET = (
    REFERENCE_LAYOUT.offset(name) for name in ("amplitude", "omega", "phase", "offset")
)


@dataclass(frozen=True)
class SinusoidalReference:
    """y_d,i(t) = A_i sin(ω_i t + φ_i) + c_i for i = 1, 2.

    Parameters
    ----------
    amplitude, omega, phase, offset : tuple of 2 floats
        A_i (rad), ω_i (rad/s), φ_i (rad), c_i (rad).
    """

    amplitude: tuple[float, float] = (math.pi / 15, math.pi / 10)
    omega: tuple[float, float] = (1.0, 1.0)
    phase: tuple[float, float] = (0.0, math.pi / 2)
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("amplitude", "omega", "phase", "offset"):
            value = getattr(self, name)
            try:
                pair = tuple(float(v) for v in value)
            except TypeError as exc:
                raise ValueError(f"reference.{name}: got {value!r}, expected two numbers") from exc
            if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
                raise ValueError(f"reference.{name}: got {value!r}, expected two finite numbers")
            object.__setattr__(self, name, pair)

    def as_array(self) -> np.ndarray:
        """Pack as (A1, A2, ω1, ω2, φ1, φ2, c1, c2) (:data:`REFERENCE_LAYOUT`)."""
        return REFERENCE_LAYOUT.pack(
            {
                "amplitude": self.amplitude,
                "omega": self.omega,
                "phase": self.phase,
                "offset": self.offset,
            }
        )

    def __call__(self, t: float) -> np.ndarray:
        """Return (y_d, ẏ_d, ÿ_d) at time t as one (6,) vector."""
        out = np.empty(6)
        evaluate_reference(float(t), self.as_array(), out)
        return out


PAPER_REFERENCE = SinusoidalReference()
"""q_d1 = (π/15) sin t, q_d2 = (π/10) cos t: the paper's printed §6 reference."""


@numba.njit(cache=True)
def evaluate_reference(t: float, p: np.ndarray, out: np.ndarray) -> None:
    """Write (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) at time t into ``out``."""
    for i in range(2):
        a, w, ph, c = p[_AMPLITUDE + i], p[_OMEGA + i], p[_PHASE + i], p[_OFFSET + i]
        arg = w * t + ph
        out[i] = a * math.sin(arg) + c
        out[2 + i] = a * w * math.cos(arg)
        out[4 + i] = -a * w * w * math.sin(arg)
