"""The reference trajectory written as a formula: ``q_d2(t) = 0.314 sin(t + π/2) rad``.

The manifest records the sinusoid y_d,i(t) = A_i sin(ω_i t + φ_i) + c_i of
:class:`afsmc.signals.reference.SinusoidalReference` (or the sum of sinusoids y_d,i(t) = c_i + Σ_k
A_ik sin(ω_ik t + φ_ik) of :class:`afsmc.signals.reference.MultisineReference`) as numbers;
:func:`reference_text` writes it the way a reader writes it: a unit factor or a zero term left out,
a phase that is a simple fraction of π written as one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

from reports.render.numbers import format_number

__all__ = ["pi_fraction", "reference_text"]

_MAX_DENOMINATOR = 12


def pi_fraction(angle: float, tolerance: float = 1e-9) -> str | None:
    """``angle`` as a fraction of π ("π/2", "−3π/4", "π"), or None when it is not one.

    Parameters
    ----------
    angle : float
        Radians.
    tolerance : float
        How close (rad) ``angle`` must be to k π / n, n ≤ 12.

    Returns
    -------
    str or None
    """
    ratio = Fraction(angle / math.pi).limit_denominator(_MAX_DENOMINATOR)
    if ratio == 0 or abs(float(ratio) * math.pi - angle) > tolerance:
        return None
    numerator = "" if abs(ratio.numerator) == 1 else str(abs(ratio.numerator))
    sign = "−" if ratio < 0 else ""
    denominator = "" if ratio.denominator == 1 else f"/{ratio.denominator}"
    return f"{sign}{numerator}π{denominator}"


def _term(value: float, text: str) -> str:
    """`` + text`` or `` − text`` after the sign of ``value``."""
    return f" {'−' if value < 0 else '+'} {text}"


def _sinusoid(amplitude: float, omega: float, phase: float, first: bool) -> str:
    """``A sin(ω t + φ)`` (first term) or `` ± |A| sin(ω t + φ)`` (a later one)."""
    argument = "t" if omega == 1 else f"{format_number(omega)} t"
    if phase != 0:
        argument += _term(phase, pi_fraction(abs(phase)) or format_number(abs(phase)))
    if first:
        factor = {1.0: "", -1.0: "−"}.get(amplitude, f"{format_number(amplitude)} ")
        return f"{factor}sin({argument})"
    size = "" if abs(amplitude) == 1 else f"{format_number(abs(amplitude))} "
    return _term(amplitude, f"{size}sin({argument})")


def _numbers(value: float | Sequence[float]) -> list[float]:
    return [float(v) for v in value] if isinstance(value, Sequence) else [float(value)]


def reference_text(
    index: int,
    amplitude: float | Sequence[float],
    omega: float | Sequence[float],
    phase: float | Sequence[float],
    offset: float,
    unit: str = "rad",
) -> str:
    """The reference of angle ``index`` as a formula.

    Parameters
    ----------
    index : int
        1 or 2 (the subscript of q_d).
    amplitude, omega, phase : float or sequence of float
        A (``unit``), ω (rad/s), φ (rad) of A sin(ω t + φ) + c; sequences of one length for a
        sum of sinusoids Σ_k A_k sin(ω_k t + φ_k) + c (a multisine reference).
    offset : float
        c (``unit``).
    unit : str
        Unit of q_d.

    Returns
    -------
    str
        E.g. ``q_d2(t) = 0.314 sin(t + π/2) rad``, ``q_d1(t) = 0.1 sin(2 t) + 0.05 rad``,
        ``q_d1(t) = 0.16 sin(0.7 t) + 0.1 sin(1.9 t + π/3) rad``, ``q_d1(t) = 0 rad``.
    """
    amplitudes, omegas, phases = _numbers(amplitude), _numbers(omega), _numbers(phase)
    parts: list[str] = []
    for a, w, phi in zip(amplitudes, omegas, phases, strict=True):
        if a != 0 and w != 0:
            parts.append(_sinusoid(a, w, phi, first=not parts))
        elif a != 0:  # ω = 0: a constant A sin φ
            offset += a * math.sin(phi)
    if offset != 0:
        parts.append(_term(offset, format_number(abs(offset))) if parts else format_number(offset))
    formula = "".join(parts) if parts else "0"
    return f"q_d{index}(t) = {formula} {unit}"
