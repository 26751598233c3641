"""Checks for study configs: one error that names the file, the field, the value and the rule.

Every check takes a :class:`Where` (the file name and the dotted path of the field, e.g.
``axes.mass.m1[2]``) and raises :class:`ConfigError` on the first problem, so a bad config
fails before any run with a single line such as::

    study.toml: axes.mass.m1[2]: got -1.0, expected a number > 0
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ConfigError",
    "Where",
    "check_bool",
    "check_int",
    "check_list",
    "check_number",
    "check_number_list",
    "check_pair",
    "check_string",
    "check_table",
]


def show(value: Any, limit: int = 120) -> str:
    """A short ``repr`` of a config value for error messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ConfigError(ValueError):
    """A study config is invalid; the message names the file, field, value and expectation.

    Attributes
    ----------
    file, field : str
        Config file name and dotted path of the offending field.
    value : Any
        The offending value (or, for an unknown key, its value).
    expected : str
        What the field should have held.
    """

    def __init__(
        self, file: str, field: str, value: Any, expected: str, *, problem: str | None = None
    ) -> None:
        self.file = file
        self.field = field
        self.value = value
        self.expected = expected
        problem = problem if problem is not None else f"got {show(value)}"
        super().__init__(f"{file}: {field}: {problem}, expected {expected}")


@dataclass(frozen=True)
class Where:
    """Location of a value in a config: file name and dotted field path."""

    file: str
    field: str

    def key(self, name: str) -> Where:
        """The location of ``name`` inside this table."""
        return Where(self.file, f"{self.field}.{name}" if self.field else name)

    def index(self, i: int) -> Where:
        """The location of item ``i`` of this list."""
        return Where(self.file, f"{self.field}[{i}]")

    def error(self, value: Any, expected: str, *, problem: str | None = None) -> ConfigError:
        """A :class:`ConfigError` at this location."""
        return ConfigError(self.file, self.field or "(top level)", value, expected, problem=problem)


def check_table(
    where: Where, value: Any, allowed: Iterable[str] | None, required: Iterable[str] = ()
) -> dict[str, Any]:
    """A table (dict) whose keys are all in ``allowed`` (None: any) and include ``required``."""
    if not isinstance(value, dict):
        keys = "" if allowed is None else f" with keys among {', '.join(allowed)}"
        raise where.error(value, f"a table{keys}")
    allowed = tuple(value if allowed is None else allowed)
    for key in value:
        if key not in allowed:
            raise where.key(key).error(
                value[key],
                f"one of the keys {', '.join(allowed)}",
                problem=f"unknown key {key!r} (value {show(value[key])})",
            )
    for key in required:
        if key not in value:
            raise where.key(key).error(None, f"this key in {where.field or 'the config'}",
                                       problem="missing")
    return value


def check_number(
    where: Where,
    value: Any,
    *,
    minimum: float | None = None,
    exclusive: bool = False,
    maximum: float | None = None,
    allow_inf: bool = False,
) -> float:
    """A real number (int or float, not bool), finite unless ``allow_inf``, within bounds."""
    rule = "a number"
    if minimum is not None:
        rule += f" {'>' if exclusive else '≥'} {minimum:g}"
    if maximum is not None:
        rule += f" ≤ {maximum:g}" if minimum is None else f" and ≤ {maximum:g}"
    if allow_inf:
        rule += " (inf allowed)"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(value, rule)
    number = float(value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise where.error(value, rule)
    if minimum is not None and (number <= minimum if exclusive else number < minimum):
        raise where.error(value, rule)
    if maximum is not None and number > maximum:
        raise where.error(value, rule)
    return number


def check_int(where: Where, value: Any, *, minimum: int | None = None) -> int:
    """An integer (not bool) ≥ ``minimum``."""
    rule = "an integer" + (f" ≥ {minimum}" if minimum is not None else "")
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(value, rule)
    if minimum is not None and value < minimum:
        raise where.error(value, rule)
    return value


def check_bool(where: Where, value: Any) -> bool:
    """A boolean (true / false)."""
    if not isinstance(value, bool):
        raise where.error(value, "true or false")
    return value


def check_string(where: Where, value: Any, *, non_empty: bool = True) -> str:
    """A string, non-empty by default."""
    if not isinstance(value, str) or (non_empty and not value.strip()):
        raise where.error(value, "a non-empty string" if non_empty else "a string")
    return value


def check_list(where: Where, value: Any, *, non_empty: bool = True) -> list[Any]:
    """A list (TOML array), non-empty by default."""
    if not isinstance(value, list):
        raise where.error(value, "a list" + (" with at least one item" if non_empty else ""))
    if non_empty and not value:
        raise where.error(value, "a non-empty list")
    return value


def check_pair(where: Where, value: Any, **bounds: Any) -> tuple[float, float]:
    """Two numbers ``[a, b]``; a single number is used for both."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        number = check_number(where, value, **bounds)
        return number, number
    if not isinstance(value, list) or len(value) != 2:
        raise where.error(value, "a number or a list of two numbers")
    first = check_number(where.index(0), value[0], **bounds)
    second = check_number(where.index(1), value[1], **bounds)
    return first, second


def check_number_list(where: Where, value: Any, **bounds: Any) -> tuple[float, ...]:
    """A non-empty list of numbers, or a table ``{start, stop, num}`` of evenly spaced ones."""
    if isinstance(value, dict):
        table = check_table(where, value, ("start", "stop", "num"), ("start", "stop", "num"))
        start = check_number(where.key("start"), table["start"], **bounds)
        stop = check_number(where.key("stop"), table["stop"], **bounds)
        num = check_int(where.key("num"), table["num"], minimum=1)
        if num == 1:
            return (start,)
        step = (stop - start) / (num - 1)
        return tuple(round(start + i * step, 12) for i in range(num))
    items = check_list(where, value)
    return tuple(check_number(where.index(i), item, **bounds) for i, item in enumerate(items))
