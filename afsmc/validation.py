"""Parameter validation shared by every controller: messages name the field, value and rule."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "FieldError",
    "ParameterError",
    "ParameterTypeError",
    "checked_array",
    "checked_bool",
    "checked_number",
    "is_number",
]


class FieldError(ValueError):
    """A field is invalid; the message names the owner, field, value and rule.

    The one shape of the project's validation errors: a controller's parameters
    (:class:`ParameterError`), a disturbance's, a drive's, a sensor's and a friction's fields.

    Attributes
    ----------
    owner : str
        What holds the field (e.g. ``"smc"``, ``"sensor"``).
    field : str
        The field (e.g. ``"K"``).
    value : Any
        The value given.
    expected : str
        What the field should have held.
    """

    def __init__(self, owner: str, field: str, value: Any, expected: str) -> None:
        self.owner, self.field, self.value, self.expected = owner, field, value, expected
        super().__init__(f"{owner}.{field}: got {value!r}, expected {expected}")

    def __reduce__(self) -> tuple:
        """Rebuilt from its fields (a worker's error pickled to the parent, a copy)."""
        return (type(self), (self.owner, self.field, self.value, self.expected))


class ParameterError(FieldError):
    """A controller parameter is invalid (owner: the controller, field: the parameter).

    Parameters
    ----------
    owner : str
        The controller, e.g. ``"smc"``.
    field : str
        The parameter, e.g. ``"K"``.
    value : Any
        The value given.
    expected : str
        What the parameter should have held.
    """


class ParameterTypeError(ParameterError, TypeError):
    """A :class:`ParameterError` of the wrong type (a :class:`TypeError` too).

    Parameters
    ----------
    owner : str
        The controller, e.g. ``"smc"``.
    field : str
        The parameter.
    value : Any
        The value given.
    expected : str
        What the parameter should have held, e.g. ``"a bool"``.
    """


def is_number(value: Any) -> bool:
    """True for a real number scalar: an int, a float or a numpy integer or floating scalar,
    not a bool (Python's or numpy's).

    The numbers :func:`checked_number` accepts, so every field checked with either accepts the
    same values (``numpy.int64(50)`` as well as ``numpy.float64(50)`` and ``50``).

    Parameters
    ----------
    value : Any
        The value tested.

    Returns
    -------
    bool
        Whether ``value`` is an instance of :class:`int`, :class:`float`, ``numpy.integer`` or
        ``numpy.floating`` and not a :class:`bool` or ``numpy.bool_``.
    """
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def checked_array(
    owner: str,
    name: str,
    value: Any,
    shape: tuple[int, ...],
    minimum: float | None = None,
    strict: bool = False,
) -> np.ndarray:
    """Broadcast ``value`` to a finite float array of ``shape``, optionally bounded below.

    Parameters
    ----------
    owner, name : str
        Controller and field names, used in the error message (``"smc.K: got ..."``).
    value : array_like
        A number or an array broadcastable to ``shape``.
    shape : tuple of int
        Required shape.
    minimum : float, optional
        Lower bound on every entry.
    strict : bool
        Whether the bound is strict (> minimum) rather than ≥ minimum.

    Returns
    -------
    ndarray
        A new read-only array of ``shape``.

    Raises
    ------
    ValueError
        If ``value`` is not numeric, does not broadcast, is not finite or breaks the bound.
    """
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(owner, name, value, f"a number or an array {shape}")
    try:
        array = np.array(np.broadcast_to(np.asarray(value, dtype=np.float64), shape))
    except (TypeError, ValueError) as exc:
        raise ParameterError(owner, name, value, f"a number or an array of shape {shape}") from exc
    if not np.all(np.isfinite(array)):
        raise ParameterError(owner, name, value, "finite values")
    if minimum is not None:
        bad = np.any(array <= minimum) if strict else np.any(array < minimum)
        if bad:
            rule = ">" if strict else "≥"
            raise ParameterError(owner, name, value, f"values {rule} {minimum:g}")
    array.flags.writeable = False
    return array


def checked_number(
    owner: str, name: str, value: Any, minimum: float = 0.0, strict: bool = False
) -> float:
    """Return ``value`` as a float after checking it is a finite real number ≥ ``minimum``.

    ``strict`` asks for > ``minimum`` instead.

    Parameters
    ----------
    owner, name : str
        Controller and field names, used in the error message (``"smc.K: got ..."``).
    value : Any
        An int, a float or a numpy integer or floating scalar.
    minimum : float, optional
        Lower bound (default 0).
    strict : bool, optional
        Whether the bound is strict (> minimum) rather than ≥ minimum (default False).

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    ValueError
        If ``value`` is not a finite number within the bound (bools are refused).
    """
    rule = f"{'>' if strict else '≥'} {minimum:g}"
    if not is_number(value):
        raise ParameterError(owner, name, value, f"a number {rule}")
    if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
        raise ParameterError(owner, name, value, f"a finite number {rule}")
    return float(value)


def checked_bool(owner: str, name: str, value: Any) -> bool:
    """Return ``value`` if it is a bool.

    Parameters
    ----------
    owner, name : str
        Controller and field names, used in the error message.
    value : Any
        The value checked.

    Returns
    -------
    bool
        ``value`` itself.

    Raises
    ------
    TypeError
        If ``value`` is not a bool.
    """
    if not isinstance(value, bool):
        raise ParameterTypeError(owner, name, value, "a bool")
    return value
