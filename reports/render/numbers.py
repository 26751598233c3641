"""How the report writes numbers: three significant digits, one notation per column.

:func:`format_number` writes one number (plain between 10⁻³ and 10⁶, else scientific, as
``2.55e4``); :func:`column_notation` and :func:`format_column` pick one notation for all the
numbers of a table column, so that a column never mixes ``25500`` with ``6.45e6``: a column
whose values span four decades or more, or holds a value outside the plain range, is written
in scientific notation throughout, any other plainly. :func:`format_ratio` writes a ratio
(``2.5×``), :func:`format_change` a relative difference (``+12 %``), and
:func:`format_value` a parameter as it ran, lists and mappings of numbers included.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any, Literal

import numpy as np

__all__ = [
    "Notation",
    "column_notation",
    "format_change",
    "format_column",
    "format_number",
    "format_ratio",
    "format_value",
]

Notation = Literal["plain", "sci"]
"""``"plain"`` (``25500``, ``0.00123``) or ``"sci"`` (``2.55e4``, ``1.23e−3``)."""

_PLAIN_LOW, _PLAIN_HIGH = 1e-3, 1e6  # |x| written plainly on its own: [_PLAIN_LOW, _PLAIN_HIGH)
_SPAN_DECADES = 4  # a column spanning this many decades is written in scientific notation


def _number(value: Any) -> float | None:
    """``value`` as a finite non-zero float, or None (text, bool, NaN, ±∞, 0)."""
    if value is None or isinstance(value, (str, bool, np.bool_)):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) and x != 0 else None


def _is_number(value: Any) -> bool:
    """Whether ``value`` is a number (0, NaN and ±∞ included) and not a bool."""
    if isinstance(value, (bool, np.bool_)):
        return False
    return isinstance(value, (int, float, np.integer, np.floating))


def _round(x: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits."""
    return float(f"{x:.{digits - 1}e}")


def _plain(x: float, digits: int) -> str:
    """``x`` to ``digits`` significant digits without an exponent (25510 → 25500)."""
    rounded = _round(x, digits)
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(rounded))))
    text = f"{rounded:.{decimals}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def _sci(x: float, digits: int) -> str:
    mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def format_number(value: Any, digits: int = 3, notation: Notation | None = None) -> str:
    """Format a number with ``digits`` significant digits; NaN and None as an en dash.

    Parameters
    ----------
    value : number, bool, str or None
        A string is returned as it is ("" and None as "–"), a bool as "yes" / "no".
    digits : int
        Significant digits.
    notation : {"plain", "sci"}, optional
        Force a notation (:func:`column_notation` picks one for a column); by default plain
        for 10⁻³ ≤ |x| < 10⁶ and scientific otherwise.

    Returns
    -------
    str
        With a proper minus sign (−); "0", "∞" and "−∞" as such.
    """
    if value is None or isinstance(value, str):
        return "–" if value in (None, "") else str(value)
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    x = float(value)
    if math.isnan(x):
        return "–"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if x == 0:
        return "0"
    if notation is None:
        notation = "plain" if _PLAIN_LOW <= abs(_round(x, digits)) < _PLAIN_HIGH else "sci"
    text = _plain(x, digits) if notation == "plain" else _sci(x, digits)
    return text.replace("-", "−")


def column_notation(values: Iterable[Any], digits: int = 3) -> Notation:
    """One notation for every number of a table column.

    Parameters
    ----------
    values : iterable
        The column's values (text, NaN, None and 0 are ignored).
    digits : int
        Significant digits they are written with.

    Returns
    -------
    {"plain", "sci"}
        ``"sci"`` when the magnitudes span four decades or more, or one of them is outside
        the plain range 10⁻³ ≤ |x| < 10⁶; ``"plain"`` otherwise (and for no numbers).
    """
    magnitudes = [abs(_round(x, digits)) for x in map(_number, values) if x is not None]
    if not magnitudes:
        return "plain"
    low, high = min(magnitudes), max(magnitudes)
    if low < _PLAIN_LOW or high >= _PLAIN_HIGH:
        return "sci"
    return "sci" if math.log10(high / low) >= _SPAN_DECADES else "plain"


def format_column(values: Iterable[Any], digits: int = 3) -> list[str]:
    """Format a column's values in one notation (:func:`column_notation`).

    Parameters
    ----------
    values : iterable
        Numbers (text, None, NaN and bools are written as :func:`format_number` does).
    digits : int
        Significant digits.

    Returns
    -------
    list of str
        One string per value, in order.
    """
    values = list(values)
    notation = column_notation(values, digits)
    return [format_number(value, digits, notation) for value in values]


def format_ratio(ratio: float, digits: int = 3) -> str:
    """A ratio as a multiple: ``2.5×`` ("–" when it is NaN or infinite).

    Parameters
    ----------
    ratio : float
        The ratio.
    digits : int, optional
        Significant digits (default 3).

    Returns
    -------
    str
        :func:`format_number` of the ratio followed by ×, or "–".
    """
    if not math.isfinite(ratio):
        return "–"
    return f"{format_number(ratio, digits)}×"


def format_change(change: float, digits: int = 3) -> str:
    """A relative difference (0.12 = 12 % more) as a signed percentage: ``+12 %``, ``−3.4 %``.

    Parameters
    ----------
    change : float
        The relative difference (a fraction, not a percentage).
    digits : int, optional
        Significant digits of the percentage (default 3).

    Returns
    -------
    str
        The percentage with its sign (+ or −) and " %"; "0 %" for no change, "–" when it is
        NaN or infinite.
    """
    if not math.isfinite(change):
        return "–"
    if change == 0:
        return "0 %"
    sign = "+" if change > 0 else "−"
    return f"{sign}{format_number(abs(100.0 * change), digits)} %"


def format_value(value: Any, digits: int = 3) -> str:
    """A parameter as it ran: numbers to ``digits`` digits, lists and mappings element-wise.

    Parameters
    ----------
    value : any
        A number, string, bool or None, or a list, tuple or mapping of them (nested).
    digits : int
        Significant digits of every number.

    Returns
    -------
    str
        ``[106, 106]`` for a list, ``{f1: 0.0889, f2: 0.0879}`` for a mapping; a list of
        numbers in one notation (:func:`column_notation`); a bool as ``true`` / ``false``
        (as TOML writes it), alone or in a list.
    """
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {format_value(v, digits)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if all(_is_number(item) for item in items):
            return "[" + ", ".join(format_column(items, digits)) + "]"
        return "[" + ", ".join(format_value(item, digits) for item in items) + "]"
    if value is None:
        return "none"
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return format_number(value, digits)
    return str(value)
