"""The kinds of a declared config key: name, type, default, bounds, unit and meaning, once.

A declaration (:mod:`study.config.declarations` lists them, table by table) is the single
source of its key: the parser reads the key with the declaration's ``parse`` (its default and
bounds), the schema describes it with :func:`study.config.schema.declared_key` (the same type,
bounds and default, as text), and the documentation renders the schema, so a default changed in
the declaration changes all three (``tests/test_config_keys.py``).

==================  ====================================================================
:class:`NumberKey`  a real or integer number with bounds (a bound may be another key,
                    Ts ≤ T, given when parsing); its default may be None (a rule the
                    parser or a later stage applies, described by ``absent``)
:class:`BoolKey`    true or false
:class:`StringKey`  a string, or one of a few choices (optionally also a table)
:class:`ListKey`    a list of items checked by the caller, empty by default
:class:`RangeKey`   a ``[low, high]`` range within bounds; its default is the fixed value
                    of a key left out
==================  ====================================================================

A default is written in the reference as the declaration writes it: ``0`` as ``0``, ``0.0``
as ``0.0`` (the parser returns a float either way).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from study.config.validation import (
    MAX_LABEL,
    Where,
    check_bool,
    check_int,
    check_list,
    check_number,
    check_string,
)

__all__ = ["BoolKey", "DeclaredKey", "ListKey", "NumberKey", "RangeKey", "StringKey"]

_SUPERSCRIPTS = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")


def _number_text(value: float) -> str:
    """A bound in words: ``0``, ``0.5``, ``10,000``, ``inf``, ``π/2``, ``−2π``."""
    if math.isinf(value):
        return "inf" if value > 0 else "−inf"
    for halves, text in ((1, "π/2"), (2, "π"), (4, "2π")):
        if abs(value) == halves * math.pi / 2:
            return text if value > 0 else f"−{text}"
    return f"{value:,g}"


def _interval(kind: str, low: str | None, low_open: bool, high: str | None, high_open: bool) -> str:
    """``kind > 0``, ``kind ≤ T``, ``kind in (0, T]``: a type and its bounds in words."""
    if low is None and high is None:
        return kind
    if high is None:
        return f"{kind} {'>' if low_open else '≥'} {low}"
    if low is None:
        return f"{kind} {'<' if high_open else '≤'} {high}"
    return f"{kind} in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"


def _default_text(value: float | int) -> str:
    """A number as TOML writes it: ``20.0``, ``0.001``, ``1``, ``inf``."""
    if isinstance(value, int):
        return str(value)
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return repr(float(value))


@dataclass(frozen=True)
class NumberKey:
    """One numeric key of a config table.

    Attributes
    ----------
    name : str
        The TOML key.
    default : float, int or None
        The value of a table that leaves the key out; None: the key has no value then (a
        rule applies it, which :attr:`absent` describes, e.g. ``"T/2"``, ``"required"``).
    meaning : str
        One sentence for the reference.
    unit : str
        Its unit (empty for a pure number).
    minimum : float or None
        Lower bound; ``exclusive`` excludes it.
    exclusive : bool
        True when the lower bound itself is refused.
    maximum : float or None
        Fixed upper bound; ``exclusive_max`` excludes it.
    maximum_key : str or None
        The key (or expression of keys, ``"T / Ts"``) whose value is the upper bound
        (inclusive), given to :meth:`parse`.
    integer : bool
        An integer key (else any real number).
    exclusive_max : bool
        True when the fixed upper bound itself is refused.
    allow_inf : bool
        ``inf`` is a value (no limit).
    absent : str
        The reference's words for the default when :attr:`default` is None.
    capped : bool
        The default is at most the upper bound given to :meth:`parse` (``store_every``: 10,
        or T / Ts if fewer).
    pair : bool
        A number or a pair of them, one per coordinate (the caller reads the pair and checks
        each number with :meth:`check`).
    """

    name: str
    default: float | int | None
    meaning: str
    unit: str = ""
    minimum: float | None = None
    exclusive: bool = False
    maximum: float | None = None
    maximum_key: str | None = None
    integer: bool = False
    exclusive_max: bool = False
    allow_inf: bool = False
    absent: str = ""
    capped: bool = False
    pair: bool = False

    def type_text(self) -> str:
        """The key's type and bounds in words, e.g. ``"number in (0, T]"``, ``"int ≥ 1"``."""
        kind = "int" if self.integer else "number"
        kind = f"{kind} or pair" if self.pair else kind
        high: str | None = self.maximum_key
        high_open = False
        if high is None and self.maximum is not None:
            bits = math.log2(self.maximum + 1) if self.integer else 0.0
            if bits >= 32 and bits.is_integer():  # a seed's 2⁶³ − 1: "[0, 2⁶³)"
                high, high_open = f"2{str(int(bits)).translate(_SUPERSCRIPTS)}", True
            else:
                high, high_open = _number_text(self.maximum), self.exclusive_max
        low = None if self.minimum is None else _number_text(self.minimum)
        return _interval(kind, low, self.exclusive, high, high_open)

    def default_text(self) -> str:
        """The default as TOML writes it (``20.0``, ``0.001``, ``1``), or :attr:`absent`."""
        return self.absent if self.default is None else _default_text(self.default)

    def fixed_default(self) -> float | int:
        """:attr:`default`, for a key that has one (a config dataclass's field default).

        Raises
        ------
        TypeError
            If the default is None (a rule).
        """
        if self.default is None:
            raise TypeError(f"config key {self.name!r}: no fixed default ({self.absent})")
        return self.default

    def parse(self, where: Where, table: dict[str, Any], *, maximum: float | None = None) -> Any:
        """The key's value in ``table`` (its default when absent), validated.

        Parameters
        ----------
        where : Where
            The table's position (errors name ``where.key(name)``).
        table : dict
            The table as read from TOML.
        maximum : float, optional
            The value of :attr:`maximum_key`, when the declaration names one.

        Returns
        -------
        float, int or None
            None when the key is absent and the default is None.

        Raises
        ------
        ConfigError
            Naming the field, the value and what was expected.
        """
        upper = maximum if self.maximum_key is not None else self.maximum
        default = self.default
        if self.capped and default is not None and upper is not None:
            default = min(default, upper)
        value = table.get(self.name, default)
        return None if value is None else self.check(where.key(self.name), value, maximum=maximum)

    def check(self, at: Where, value: Any, *, maximum: float | None = None) -> Any:
        """``value`` validated against the declared type and bounds (``at`` names it).

        Parameters
        ----------
        at : Where
            The value's position (e.g. ``where.key(name)``, or an item of a pair).
        value : Any
            The value as read from TOML.
        maximum : float, optional
            The value of :attr:`maximum_key`, when the declaration names one.

        Returns
        -------
        float or int

        Raises
        ------
        ConfigError
            Naming the field, the value and what was expected.
        """
        upper = maximum if self.maximum_key is not None else self.maximum
        if self.integer:
            low = None if self.minimum is None else int(self.minimum)
            high = None if upper is None else int(upper)
            return check_int(at, value, minimum=low, maximum=high)
        return check_number(
            at,
            value,
            minimum=self.minimum,
            exclusive=self.exclusive,
            maximum=upper,
            exclusive_max=self.exclusive_max and self.maximum_key is None,
            allow_inf=self.allow_inf,
        )


@dataclass(frozen=True)
class BoolKey:
    """A true-or-false key: name, default and meaning.

    Attributes
    ----------
    name : str
        The TOML key.
    default : bool
        The value of a table that leaves the key out.
    meaning : str
        One sentence for the reference.
    unit : str
        Always empty (the declarations' common shape).
    """

    name: str
    default: bool
    meaning: str
    unit: str = ""

    def type_text(self) -> str:
        """``"bool"``."""
        return "bool"

    def default_text(self) -> str:
        """``"true"`` or ``"false"``."""
        return "true" if self.default else "false"

    def parse(self, where: Where, table: dict[str, Any]) -> bool:
        """The key's value in ``table`` (its default when absent), validated.

        Raises
        ------
        ConfigError
            If the value is not a boolean.
        """
        return check_bool(where.key(self.name), table.get(self.name, self.default))


@dataclass(frozen=True)
class StringKey:
    """A string key, or one of :attr:`choices`.

    Attributes
    ----------
    name : str
        The TOML key.
    default : str or None
        The value of a table that leaves the key out; None: a rule's value, given to
        :meth:`parse` as ``fallback`` and described by :attr:`absent`.
    meaning : str
        One sentence for the reference.
    unit : str
        Always empty (the declarations' common shape).
    choices : tuple of str
        The values allowed (empty: any string); the caller checks them (:meth:`value`).
    or_table : bool
        A table is also a value (``[simulation] reference``).
    kind : str
        The type in words when there are no choices (``"string"``, ``"controller label"``).
    non_empty : bool
        True refuses an empty or whitespace-only string (default True), the rule of
        :func:`~study.config.validation.check_string`.
    max_length : int
        Most characters of the string (default
        :data:`~study.config.validation.MAX_LABEL`), the rule of
        :func:`~study.config.validation.check_string`.
    absent : str
        The reference's words for the default when :attr:`default` is None.
    """

    name: str
    default: str | None
    meaning: str
    unit: str = ""
    choices: tuple[str, ...] = ()
    or_table: bool = False
    kind: str = "string"
    non_empty: bool = True
    max_length: int = MAX_LABEL
    absent: str = ""

    def type_text(self) -> str:
        """``"string"``, or the choices: ``'"paper", "exciting", "plant" or table'``."""
        if not self.choices:
            return self.kind
        items = [f'"{choice}"' for choice in self.choices] + (["table"] if self.or_table else [])
        return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} or {items[-1]}"

    def default_text(self) -> str:
        """The default as TOML writes it (``"paper"``), or :attr:`absent`."""
        return self.absent if self.default is None else f'"{self.default}"'

    def value(self, table: dict[str, Any], fallback: str | None = None) -> Any:
        """The key's raw value in ``table``: as written, else the default (or ``fallback``)."""
        return table.get(self.name, self.default if self.default is not None else fallback)

    def parse(self, where: Where, table: dict[str, Any], *, fallback: str | None = None) -> str:
        """The key's string in ``table`` (its default, or ``fallback``, when absent), validated.

        Raises
        ------
        ConfigError
            If the value is not a string of the declared length.
        """
        return check_string(
            where.key(self.name),
            self.value(table, fallback),
            non_empty=self.non_empty,
            max_length=self.max_length,
        )


@dataclass(frozen=True)
class ListKey:
    """A list key whose items the caller checks (``[report] within_cell``); empty by default.

    Attributes
    ----------
    name : str
        The TOML key.
    meaning : str
        One sentence for the reference.
    item : str
        The type in words, e.g. ``"list of axis names"``.
    unit : str
        Always empty (the declarations' common shape).
    default : tuple
        The items of a table that leaves the key out (default: none).
    """

    name: str
    meaning: str
    item: str
    """The type in words, e.g. ``"list of axis names"``."""
    unit: str = ""
    default: tuple[Any, ...] = ()

    def type_text(self) -> str:
        """:attr:`item`."""
        return self.item

    def default_text(self) -> str:
        """The default as TOML writes it (``[]``)."""
        return "[" + ", ".join(json.dumps(item) for item in self.default) + "]"

    def parse(self, where: Where, table: dict[str, Any]) -> list[Any]:
        """The key's list in ``table`` (its default when absent).

        Raises
        ------
        ConfigError
            If the value is not a list.
        """
        return check_list(
            where.key(self.name), table.get(self.name, list(self.default)), non_empty=False
        )


@dataclass(frozen=True)
class RangeKey:
    """A ``[low, high]`` range within bounds (``[sampling]``); equal ends fix the value.

    Attributes
    ----------
    name : str
        The TOML key (a sampled dimension).
    default : float or int
        The fixed value of a table that leaves the key out.
    meaning : str
        A noun phrase (``"pendulum-mass factor"``) that the reference and the errors complete.
    unit : str
        Its unit (empty for a pure number).
    minimum : float or None
        Lower bound of both ends (None: none); ``exclusive`` excludes it.
    exclusive : bool
        True when the lower bound itself is refused.
    maximum : float or None
        Upper bound of both ends (None: none; an infinite one is not shown in
        :meth:`type_text`); ``exclusive_max`` excludes it.
    exclusive_max : bool
        True when the upper bound itself is refused.
    """

    name: str
    default: float | int
    meaning: str
    unit: str = ""
    minimum: float | None = None
    exclusive: bool = False
    maximum: float | None = None
    exclusive_max: bool = False

    @property
    def described(self) -> str:
        """The meaning with its unit: ``"disturbance frequency, Hz"``."""
        return f"{self.meaning}, {self.unit}" if self.unit else self.meaning

    def type_text(self) -> str:
        """``"[low, high] > 0"``, ``"[low, high] in (−π/2, π/2)"``."""
        low = None if self.minimum is None else _number_text(self.minimum)
        finite = self.maximum is not None and math.isfinite(self.maximum)
        high = _number_text(self.maximum) if finite and self.maximum is not None else None
        return _interval("[low, high]", low, self.exclusive, high, self.exclusive_max)

    def default_text(self) -> str:
        """The fixed value as TOML writes it."""
        return _default_text(self.default)

    def parse(self, where: Where, table: dict[str, Any]) -> tuple[float, float] | None:
        """The range in ``table``, or None when the key is absent (the default applies).

        Raises
        ------
        ConfigError
            If it is not ``[low, high]`` with low ≤ high within the bounds.
        """
        if self.name not in table:
            return None
        at = where.key(self.name)
        item = table[self.name]
        if not isinstance(item, list) or len(item) != 2:
            raise at.error(item, f"a range [low, high] of the {self.described}")
        low, high = (
            check_number(
                at.index(i),
                item[i],
                minimum=self.minimum,
                exclusive=self.exclusive,
                maximum=self.maximum,
                exclusive_max=self.exclusive_max,
            )
            for i in (0, 1)
        )
        if low > high:
            raise at.error(item, f"[low, high] with low ≤ high ({self.described})")
        return low, high


DeclaredKey = NumberKey | BoolKey | StringKey | ListKey | RangeKey
"""Any declared key (each has ``name``, ``meaning``, ``unit``, ``type_text``, ``default_text``
and ``parse``)."""
