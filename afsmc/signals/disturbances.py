"""Torque disturbances d(t) on the pendulum angles, evaluated inside the simulation loop.

Each disturbance is a pure function of time (and, for noise, of a seed), so every RK4 stage
sees the exact value and a run is the same in every process.

=========  ==================================================================  ==============
kind       d_i(t)                                                              parameters
=========  ==================================================================  ==============
none       0
constant   a_i                                                                 amplitude
step       a_i for t ≥ t_on, else 0                                            amplitude, t_on
sinusoid   a_i sin(2π f t + φ)                                                 amplitude,
                                                                               frequency, phase
impulse    a_i for t_on ≤ t < t_on + width (a rectangular pulse of area a w)   amplitude, t_on,
                                                                               width
noise      Σ_k (a_i √(2/M)) sin(2π f_k t + φ_ik), f_k ~ U[0, cutoff),          amplitude (RMS),
           φ_ik ~ U[0, 2π) (band-limited, RMS a_i; f and φ drawn from the      cutoff, seed,
           seed)                                                               components
=========  ==================================================================  ==============
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, ClassVar

import numba
import numpy as np

from afsmc.layout import ParameterLayout
from afsmc.validation import FieldError, is_number

__all__ = [
    "DISTURBANCE_KINDS",
    "LAYOUT",
    "Disturbance",
    "DisturbanceError",
    "DisturbanceKind",
    "disturbance_scalar",
    "evaluate_disturbance",
]


class DisturbanceKind(IntEnum):
    """The kinds of disturbance; the lower-case member name is the config's ``kind``.

    Parameters
    ----------
    value : int
        A kind code, 0 to 5: ``DisturbanceKind(3)`` is ``DisturbanceKind.SINUSOID`` (a
        :class:`ValueError` for an int that is no member's).
    names, module, qualname, type, start, boundary : optional
        Those of the :class:`enum.Enum` functional API (which creates an enum): ignored while
        ``names`` is None (its default); a :class:`TypeError` otherwise, since an enum with
        members cannot be extended.
    """

    NONE = 0
    CONSTANT = 1
    STEP = 2
    SINUSOID = 3
    IMPULSE = 4
    NOISE = 5


DISTURBANCE_KINDS = tuple(kind.name.lower() for kind in DisturbanceKind)
_CODE = {kind.name.lower(): int(kind) for kind in DisturbanceKind}
# plain ints: the compiled code compares against them as compile-time constants
_CONSTANT, _STEP, _SINUSOID, _IMPULSE, _NOISE = (
    int(k)
    for k in (
        DisturbanceKind.CONSTANT,
        DisturbanceKind.STEP,
        DisturbanceKind.SINUSOID,
        DisturbanceKind.IMPULSE,
        DisturbanceKind.NOISE,
    )
)
LAYOUT = ParameterLayout(
    "disturbance",
    [
        ("amplitude", 2),
        ("t_on", 1),
        ("width", 1),
        ("frequency", 1),
        ("phase", 1),
        ("components", 1),
        ("spare", 1),
    ],
)
"""The packed header (for noise the m drawn frequencies, then the 2 × m phases follow)."""
_A, _TON, _WIDTH, _FREQ, _PHASE, _M = (
    LAYOUT.offset(f) for f in ("amplitude", "t_on", "width", "frequency", "phase", "components")
)
_HEADER = LAYOUT.size


class DisturbanceError(FieldError):
    """A disturbance field is invalid (:class:`~afsmc.validation.FieldError` with the owner
    ``"disturbance"``).

    Parameters
    ----------
    field : str
        The invalid field, e.g. ``"amplitude"``.
    value : Any
        The value given.
    expected : str
        What the field should have held.
    """

    def __init__(self, field: str, value: Any, expected: str) -> None:
        super().__init__("disturbance", field, value, expected)

    def __reduce__(self) -> tuple:
        """Rebuilt from its fields (a worker's error pickled to the parent, a copy)."""
        return (type(self), (self.field, self.value, self.expected))


@dataclass(frozen=True)
class Disturbance:
    """A torque disturbance on (q1, q2), N·m; see the module table for the kinds.

    Parameters
    ----------
    kind : str
        ``"none"`` (default), ``"constant"``, ``"step"``, ``"sinusoid"``, ``"impulse"`` or
        ``"noise"`` (:data:`DISTURBANCE_KINDS`).
    amplitude : float or pair of float
        a = (a1, a2), N·m, finite; one number applies to both angles (default 0). For noise,
        the RMS of each component.
    t_on : float
        Onset t_on ≥ 0 of a step or an impulse, s, finite (default 0).
    width : float
        Duration ≥ 0 of an impulse, s, finite, > 0 for an impulse (default 0).
    frequency : float
        f ≥ 0 of a sinusoid, Hz, finite, > 0 for a sinusoid (default 0).
    phase : float
        φ of a sinusoid, rad, finite (default 0).
    cutoff : float
        Band limit ≥ 0 of noise, Hz, finite, > 0 for noise (default 0): the frequencies are drawn
        from [0, cutoff).
    seed : int
        Seed ≥ 0 of the noise's frequencies and phases (default 0; read for noise only).
    components : int
        Number M ≥ 1 of the noise's sinusoids (default 64; read for noise only).

    Raises
    ------
    ValueError
        On an unknown kind or a parameter out of range (the message names it).
    """

    kind: str = "none"
    amplitude: tuple[float, float] = (0.0, 0.0)
    t_on: float = 0.0
    width: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0
    cutoff: float = 0.0
    seed: int = 0
    components: int = 64

    FIELDS: ClassVar[tuple[str, ...]] = (
        "kind",
        "amplitude",
        "t_on",
        "width",
        "frequency",
        "phase",
        "cutoff",
        "seed",
        "components",
    )

    def __post_init__(self) -> None:
        if self.kind not in _CODE:
            raise DisturbanceError("kind", self.kind, f"one of {', '.join(DISTURBANCE_KINDS)}")
        try:
            amp = np.broadcast_to(np.asarray(self.amplitude, dtype=np.float64), (2,))
        except (TypeError, ValueError):
            amp = np.array([np.nan])
        if amp.shape != (2,) or not np.all(np.isfinite(amp)):
            raise DisturbanceError(
                "amplitude", self.amplitude, "a finite number or a pair of them (N·m)"
            )
        object.__setattr__(self, "amplitude", (float(amp[0]), float(amp[1])))
        for name in ("t_on", "width", "frequency", "cutoff"):
            value = getattr(self, name)
            if not (is_number(value) and math.isfinite(value) and value >= 0):
                raise DisturbanceError(name, value, "a finite number ≥ 0")
        if not (is_number(self.phase) and math.isfinite(self.phase)):
            raise DisturbanceError("phase", self.phase, "a finite number (rad)")
        if self.kind == "impulse" and not self.width > 0:
            raise DisturbanceError("width", self.width, "> 0 for an impulse")
        if self.kind == "sinusoid" and not self.frequency > 0:
            raise DisturbanceError("frequency", self.frequency, "> 0 for a sinusoid")
        if self.kind == "noise":
            if not self.cutoff > 0:
                raise DisturbanceError("cutoff", self.cutoff, "> 0 Hz for noise")
            if isinstance(self.components, bool) or not (
                isinstance(self.components, int) and self.components >= 1
            ):
                raise DisturbanceError("components", self.components, "an int ≥ 1")
            if isinstance(self.seed, bool) or not (isinstance(self.seed, int) and self.seed >= 0):
                raise DisturbanceError("seed", self.seed, "an int ≥ 0")

    @classmethod
    def from_mapping(cls, spec: dict[str, Any]) -> Disturbance:
        """Build from a config table, naming any unknown key."""
        unknown = sorted(set(spec) - set(cls.FIELDS))
        if unknown:
            raise ValueError(
                f"disturbance: unknown key(s) {', '.join(unknown)}; expected some of "
                f"{', '.join(cls.FIELDS)}"
            )
        return cls(**spec)

    @property
    def code(self) -> int:
        """Integer kind code used by :func:`evaluate_disturbance`."""
        return _CODE[self.kind]

    def as_array(self) -> np.ndarray:
        """Pack the parameters (and, for noise, the drawn frequencies and phases)."""
        noise = self.kind == "noise"
        header = LAYOUT.pack(
            {
                "amplitude": self.amplitude,
                "t_on": self.t_on,
                "width": self.width,
                "frequency": self.frequency,
                "phase": self.phase,
                "components": self.components if noise else 0.0,
                "spare": 0.0,
            }
        )
        if not noise:
            return header
        m = self.components
        rng = np.random.Generator(np.random.PCG64(self.seed))
        freqs = rng.uniform(0.0, self.cutoff, m)
        phases = rng.uniform(0.0, 2.0 * math.pi, (2, m))
        return np.concatenate([header, freqs, phases.ravel()])

    def __call__(self, t: float) -> np.ndarray:
        """d(t) as a (2,) vector."""
        out = np.empty(2)
        evaluate_disturbance(float(t), self.code, self.as_array(), out)
        return out


@numba.njit(cache=True)
def evaluate_disturbance(t: float, kind: int, p: np.ndarray, out: np.ndarray) -> None:
    """Write d(t) into ``out`` for the packed disturbance (kind code, p)."""
    out[0], out[1] = disturbance_scalar(t, kind, p)


@numba.njit(cache=True)
def disturbance_scalar(t: float, kind: int, p: np.ndarray) -> tuple[float, float]:
    """d(t) = (d1, d2) for the packed disturbance (kind code, p), without an output array."""
    a1, a2 = p[_A], p[_A + 1]
    scale = 0.0
    if kind == _CONSTANT:
        scale = 1.0
    elif kind == _STEP:
        scale = 1.0 if t >= p[_TON] else 0.0
    elif kind == _SINUSOID:
        scale = math.sin(2.0 * math.pi * p[_FREQ] * t + p[_PHASE])
    elif kind == _IMPULSE:
        scale = 1.0 if (t >= p[_TON] and t < p[_TON] + p[_WIDTH]) else 0.0
    elif kind == _NOISE:
        m = int(p[_M])
        gain = math.sqrt(2.0 / m)
        s1 = 0.0
        s2 = 0.0
        for k in range(m):
            arg = 2.0 * math.pi * p[_HEADER + k] * t
            s1 += math.sin(arg + p[_HEADER + m + k])
            s2 += math.sin(arg + p[_HEADER + 2 * m + k])
        return a1 * gain * s1, a2 * gain * s2
    return a1 * scale, a2 * scale
