"""Reference trajectories with exact derivatives: a sinusoid per output (paper §6), or a sum
of sinusoids per output (an exciting reference, for identification).

The paper prints q_d1 = (π/15) sin t and q_d2 = (π/15) cos t + (π/30) cos t, which is
(π/10) cos t. :data:`PAPER_REFERENCE` keeps the printed one. :data:`EXCITING_REFERENCE` is a
multisine, three incommensurate sinusoids per angle between 0.7 and 4.3 rad/s.

Both kinds give (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) at a time (``reference(t)``) and on a
whole sample grid t_k = k Ts (:meth:`SinusoidalReference.samples`,
:meth:`MultisineReference.samples`), the table the simulator reads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numba
import numpy as np

from afsmc.layout import ParameterLayout

__all__ = [
    "EXCITING_REFERENCE",
    "MAX_MULTISINE_COMPONENTS",
    "MULTISINE_CODE",
    "PAPER_REFERENCE",
    "REFERENCE_LAYOUT",
    "MultisineReference",
    "Reference",
    "SinusoidalReference",
    "evaluate_multisine",
    "evaluate_reference",
    "multisine_table",
    "sinusoid_table",
]

REFERENCE_LAYOUT = ParameterLayout(
    "reference", (("amplitude", 2), ("omega", 2), ("phase", 2), ("offset", 2))
)
"""The packed reference vector (A1, A2, ω1, ω2, φ1, φ2, c1, c2) of :func:`evaluate_reference`."""
_AMPLITUDE, _OMEGA, _PHASE, _OFFSET = (
    REFERENCE_LAYOUT.offset(name) for name in ("amplitude", "omega", "phase", "offset")
)

MULTISINE_CODE = -2.0
"""The first number of a packed :class:`MultisineReference` (a sinusoid's first is A1)."""
MAX_MULTISINE_COMPONENTS = 16
"""Most sinusoids of one channel of a :class:`MultisineReference`."""
_FALL_ANGLE = math.pi / 2
"""|q| beyond which the pendulum counts as fallen (rad)."""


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

    def samples(self, Ts: float, n_steps: int) -> np.ndarray:
        """The reference at every sample t_k = k Ts, k = 0 … n_steps.

        Parameters
        ----------
        Ts : float
            Sample period, s.
        n_steps : int
            Number of steps (the table has ``n_steps + 1`` rows).

        Returns
        -------
        ndarray, shape (n_steps + 1, 6)
            Row k is (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) at the float time ``k * Ts``.
        """
        return sinusoid_table(self.as_array(), float(Ts), int(n_steps))


PAPER_REFERENCE = SinusoidalReference()
"""q_d1 = (π/15) sin t, q_d2 = (π/10) cos t: the paper's printed §6 reference."""


Channels: TypeAlias = tuple[tuple[float, ...], tuple[float, ...]]
"""One tuple of numbers per angle (q1, q2)."""


def _channels(name: str, value: Any) -> Channels:
    """``value`` as two tuples of finite floats, one per angle, each of 1 … 16 numbers."""
    expected = f"two lists (one per angle) of 1 to {MAX_MULTISINE_COMPONENTS} finite numbers each"
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != 2:
        raise ValueError(f"reference.{name}: got {value!r}, expected {expected}")
    channels = []
    for i, channel in enumerate(value):
        if isinstance(channel, (str, bytes)) or not isinstance(channel, Sequence):
            raise ValueError(f"reference.{name}[{i}]: got {channel!r}, expected a list of numbers")
        try:
            numbers = tuple(float(v) for v in channel)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"reference.{name}[{i}]: got {channel!r}, expected a list of numbers"
            ) from exc
        if not 1 <= len(numbers) <= MAX_MULTISINE_COMPONENTS:
            raise ValueError(
                f"reference.{name}[{i}]: got {channel!r} ({len(numbers)} numbers), expected 1 "
                f"to {MAX_MULTISINE_COMPONENTS} numbers"
            )
        if not all(math.isfinite(v) for v in numbers):
            raise ValueError(f"reference.{name}[{i}]: got {channel!r}, expected finite numbers")
        channels.append(numbers)
    return channels[0], channels[1]


@dataclass(frozen=True)
class MultisineReference:
    """y_d,i(t) = c_i + Σ_k A_ik sin(ω_ik t + φ_ik) for i = 1, 2: a sum of sinusoids per angle.

    Each angle has its own number of sinusoids (1 … :data:`MAX_MULTISINE_COMPONENTS`); the
    derivatives ẏ_d,i = Σ_k A_ik ω_ik cos(ω_ik t + φ_ik) and ÿ_d,i = −Σ_k A_ik ω_ik² sin(ω_ik t
    + φ_ik) are exact.

    Parameters
    ----------
    amplitude : pair of sequences of float
        A_ik (rad), one sequence per angle.
    omega : pair of sequences of float
        ω_ik ≥ 0 (rad/s), as many per angle as ``amplitude``.
    phase : pair of sequences of float, optional
        φ_ik (rad), as many per angle as ``amplitude`` (default all 0).
    offset : pair of float
        c_i (rad) (default 0).

    Raises
    ------
    ValueError
        Naming the field and the value: a channel that is not 1 … 16 finite numbers, channels
        of ``omega`` or ``phase`` not as long as ``amplitude``'s, an ω < 0, an offset that is
        not two finite numbers, or an angle whose bound |c_i| + Σ_k |A_ik| is not below π/2
        (beyond π/2 the pendulum counts as fallen).

    Notes
    -----
    :meth:`as_array` packs (:data:`MULTISINE_CODE`, n1, n2, c1, c2, A_1·, ω_1·, φ_1·, A_2·,
    ω_2·, φ_2·), n_i the number of sinusoids of angle i, ``A_i·`` its n_i amplitudes and so
    on: 5 + 3 (n1 + n2) ≥ 11 numbers, never the 8 of a :class:`SinusoidalReference`.
    """

    amplitude: Channels
    omega: Channels
    phase: Channels | None = None
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        amplitude = _channels("amplitude", self.amplitude)
        omega = _channels("omega", self.omega)
        phase = (
            (tuple(0.0 for _ in amplitude[0]), tuple(0.0 for _ in amplitude[1]))
            if self.phase is None
            else _channels("phase", self.phase)
        )
        for name, channels in (("omega", omega), ("phase", phase)):
            for i in range(2):
                if len(channels[i]) != len(amplitude[i]):
                    raise ValueError(
                        f"reference.{name}[{i}]: got {list(channels[i])!r} "
                        f"({len(channels[i])} numbers), expected {len(amplitude[i])} numbers, "
                        f"one per amplitude of reference.amplitude[{i}]"
                    )
        for i in range(2):
            if any(w < 0 for w in omega[i]):
                raise ValueError(
                    f"reference.omega[{i}]: got {list(omega[i])!r}, expected frequencies ≥ 0 rad/s"
                )
        try:
            offset = tuple(float(v) for v in self.offset)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"reference.offset: got {self.offset!r}, expected two numbers"
            ) from exc
        if len(offset) != 2 or not all(math.isfinite(v) for v in offset):
            raise ValueError(f"reference.offset: got {self.offset!r}, expected two finite numbers")
        for i in range(2):
            bound = abs(offset[i]) + sum(abs(a) for a in amplitude[i])
            if not bound < _FALL_ANGLE:
                raise ValueError(
                    f"reference.amplitude[{i}]: got {list(amplitude[i])!r} with offset "
                    f"{offset[i]!r}, |offset| + Σ |amplitude| = {bound:.6g} rad, expected "
                    f"below π/2 ≈ {_FALL_ANGLE:.6g} rad (the pendulum's range: beyond π/2 "
                    "it counts as fallen)"
                )
        object.__setattr__(self, "amplitude", amplitude)
        object.__setattr__(self, "omega", omega)
        object.__setattr__(self, "phase", phase)
        object.__setattr__(self, "offset", offset)

    @property
    def components(self) -> tuple[int, int]:
        """The number of sinusoids of each angle, (n1, n2)."""
        return len(self.amplitude[0]), len(self.amplitude[1])

    def as_array(self) -> np.ndarray:
        """Pack as (code, n1, n2, c1, c2, A_1·, ω_1·, φ_1·, A_2·, ω_2·, φ_2·) (see Notes)."""
        assert self.phase is not None  # filled in by __post_init__
        n1, n2 = self.components
        parts: list[float] = [MULTISINE_CODE, float(n1), float(n2), *self.offset]
        for i in range(2):
            parts += [*self.amplitude[i], *self.omega[i], *self.phase[i]]
        return np.array(parts, dtype=np.float64)

    def __call__(self, t: float) -> np.ndarray:
        """Return (y_d, ẏ_d, ÿ_d) at time t as one (6,) vector."""
        out = np.empty(6)
        evaluate_multisine(float(t), self.as_array(), out)
        return out

    def samples(self, Ts: float, n_steps: int) -> np.ndarray:
        """The reference at every sample t_k = k Ts, k = 0 … n_steps.

        Parameters
        ----------
        Ts : float
            Sample period, s.
        n_steps : int
            Number of steps (the table has ``n_steps + 1`` rows).

        Returns
        -------
        ndarray, shape (n_steps + 1, 6)
            Row k is (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) at the float time ``k * Ts``.
        """
        return multisine_table(self.as_array(), float(Ts), int(n_steps))


Reference: TypeAlias = SinusoidalReference | MultisineReference
"""Either kind of reference (both have ``as_array``, ``__call__`` and ``samples``)."""


EXCITING_REFERENCE = MultisineReference(
    amplitude=((0.16, 0.10, 0.07), (0.15, 0.09, 0.06)),
    omega=((0.7, 1.9, 3.7), (0.9, 2.3, 4.3)),
    phase=((0.0, math.pi / 3, 2 * math.pi / 3), (math.pi / 2, 5 * math.pi / 6, math.pi / 6)),
)
"""An exciting reference for identification: three sinusoids per angle.

q_d1 = 0.16 sin(0.7 t) + 0.10 sin(1.9 t + π/3) + 0.07 sin(3.7 t + 2π/3),
q_d2 = 0.15 sin(0.9 t + π/2) + 0.09 sin(2.3 t + 5π/6) + 0.06 sin(4.3 t + π/6) (rad),
six incommensurate frequencies between 0.7 and 4.3 rad/s. Bounds for every t (Σ |A|, Σ |A ω|,
Σ |A ω²|): |q_d1| ≤ 0.33, |q_d2| ≤ 0.30 rad; |q̇_d1| ≤ 0.561, |q̇_d2| ≤ 0.600 rad/s;
|q̈_d1| ≤ 1.40, |q̈_d2| ≤ 1.71 rad/s². Peaks measured on 0 … 20 s (1 ms grid): |q_d1| 0.301,
|q_d2| 0.283 rad; |q̇_d1| 0.533, |q̇_d2| 0.551 rad/s; |q̈_d1| 1.360, |q̈_d2| 1.650 rad/s².
"""


@numba.njit(cache=True)
def evaluate_reference(t: float, p: np.ndarray, out: np.ndarray) -> None:
    """Write (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) at time t into ``out``."""
    for i in range(2):
        a, w, ph, c = p[_AMPLITUDE + i], p[_OMEGA + i], p[_PHASE + i], p[_OFFSET + i]
        arg = w * t + ph
        out[i] = a * math.sin(arg) + c
        out[2 + i] = a * w * math.cos(arg)
        out[4 + i] = -a * w * w * math.sin(arg)


@numba.njit(cache=True)
def evaluate_multisine(t: float, p: np.ndarray, out: np.ndarray) -> None:
    """Write (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2) of a packed multisine at time t into ``out``.

    ``p`` is :meth:`MultisineReference.as_array`.
    """
    start = 5
    for i in range(2):
        n = int(p[1 + i])
        y = p[3 + i]
        dy = 0.0
        ddy = 0.0
        for k in range(n):
            a, w, ph = p[start + k], p[start + n + k], p[start + 2 * n + k]
            arg = w * t + ph
            s = math.sin(arg)
            y += a * s
            dy += a * w * math.cos(arg)
            ddy -= a * w * w * s
        out[i] = y
        out[2 + i] = dy
        out[4 + i] = ddy
        start += 3 * n


@numba.njit(cache=True)
def sinusoid_table(ref_p: np.ndarray, Ts: float, n_steps: int) -> np.ndarray:
    """A packed :class:`SinusoidalReference` at every sample t_k = k Ts, k ≤ n_steps.

    The same function at the same float times as evaluating it in a loop, so the same bits.
    """
    table = np.empty((n_steps + 1, 6))
    r = np.empty(6)
    for k in range(n_steps + 1):
        evaluate_reference(k * Ts, ref_p, r)
        for i in range(6):
            table[k, i] = r[i]
    return table


@numba.njit(cache=True)
def multisine_table(ref_p: np.ndarray, Ts: float, n_steps: int) -> np.ndarray:
    """A packed :class:`MultisineReference` at every sample t_k = k Ts, k ≤ n_steps."""
    table = np.empty((n_steps + 1, 6))
    r = np.empty(6)
    for k in range(n_steps + 1):
        evaluate_multisine(k * Ts, ref_p, r)
        for i in range(6):
            table[k, i] = r[i]
    return table
