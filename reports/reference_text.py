"""The reference trajectory written as a formula: ``q_d2(t) = 0.314 sin(t + π/2) rad``.

The manifest records the sinusoid y_d,i(t) = A_i sin(ω_i t + φ_i) + c_i of
:class:`study.reference.SinusoidalReference` as numbers; :func:`reference_text` writes it the
way a reader writes it: a unit factor or a zero term left out, a phase that is a simple
fraction of π written as one.
"""

from __future__ import annotations

import math
from fractions import Fraction

from reports.numbers import format_number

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


def reference_text(
    index: int, amplitude: float, omega: float, phase: float, offset: float, unit: str = "rad"
) -> str:
    """The reference of angle ``index`` as a formula.

    Parameters
    ----------
    index : int
        1 or 2 (the subscript of q_d).
    amplitude, omega, phase, offset : float
        A (``unit``), ω (rad/s), φ (rad), c (``unit``) of A sin(ω t + φ) + c.
    unit : str
        Unit of q_d.

    Returns
    -------
    str
        E.g. ``q_d2(t) = 0.314 sin(t + π/2) rad``, ``q_d1(t) = 0.1 sin(2 t) + 0.05 rad``,
        ``q_d1(t) = 0 rad``.
    """
    parts = []
    if amplitude != 0 and omega != 0:
        argument = "t" if omega == 1 else f"{format_number(omega)} t"
        if phase != 0:
            argument += _term(phase, pi_fraction(abs(phase)) or format_number(abs(phase)))
        factor = {1.0: "", -1.0: "−"}.get(amplitude, f"{format_number(amplitude)} ")
        parts.append(f"{factor}sin({argument})")
    elif amplitude != 0:  # ω = 0: a constant A sin φ
        offset += amplitude * math.sin(phase)
    if offset != 0:
        parts.append(_term(offset, format_number(abs(offset))) if parts else format_number(offset))
    formula = "".join(parts) if parts else "0"
    return f"q_d{index}(t) = {formula} {unit}"
