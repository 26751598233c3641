"""Config keys declared once: name, type, default, bounds, unit and meaning.

A :class:`NumberKey` is the single source of a numeric key: the parser reads the key with
:meth:`NumberKey.parse` (its default and bounds), the schema describes it with
:func:`study.config.schema.declared_key` (the same default and bounds, as text), and the
documentation renders the schema, so a default changed here changes all three
(``tests/test_config_keys.py``). A bound that depends on another key (Ts ≤ T) is named in
the declaration and given when parsing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from study.config.validation import MAX_SUBSTEPS, Where, check_int, check_number

__all__ = ["SIMULATION_NUMBERS", "NumberKey"]


@dataclass(frozen=True)
class NumberKey:
    """One numeric key of a config table.

    Attributes
    ----------
    name : str
        The TOML key.
    default : float or int
        The value of a table that leaves the key out.
    meaning : str
        One sentence for the reference.
    unit : str
        Its unit (empty for a pure number).
    minimum : float or None
        Lower bound; ``exclusive`` excludes it.
    exclusive : bool
        True when the bound itself is refused.
    maximum : float or None
        Fixed upper bound (inclusive).
    maximum_key : str or None
        The key whose value is the upper bound (inclusive), given to :meth:`parse`.
    integer : bool
        An integer key (else any real number).
    """

    name: str
    default: float | int
    meaning: str
    unit: str = ""
    minimum: float | None = None
    exclusive: bool = False
    maximum: float | None = None
    maximum_key: str | None = None
    integer: bool = False

    def type_text(self) -> str:
        """The key's type and bounds in words, e.g. ``"number in (0, T]"``, ``"int ≥ 1"``."""
        kind = "int" if self.integer else "number"
        upper = self.maximum_key or (None if self.maximum is None else f"{self.maximum:,g}")
        if self.minimum is None:
            return kind if upper is None else f"{kind} ≤ {upper}"
        low = f"{self.minimum:g}"
        if upper is None:
            return f"{kind} {'>' if self.exclusive else '≥'} {low}"
        return f"{kind} in {'(' if self.exclusive else '['}{low}, {upper}]"

    def default_text(self) -> str:
        """The default as TOML writes it (``20.0``, ``0.001``, ``1``)."""
        if self.integer:
            return str(int(self.default))
        value = float(self.default)
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")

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
        float or int

        Raises
        ------
        ConfigError
            Naming the field, the value and what was expected.
        """
        value = table.get(self.name, self.default)
        upper = maximum if self.maximum_key is not None else self.maximum
        at = where.key(self.name)
        if self.integer:
            low = None if self.minimum is None else int(self.minimum)
            high = None if upper is None else int(upper)
            return check_int(at, value, minimum=low, maximum=high)
        return check_number(
            at, value, minimum=self.minimum, exclusive=self.exclusive, maximum=upper
        )


SIMULATION_NUMBERS = {
    key.name: key
    for key in (
        NumberKey("T", 20.0, "Duration of a run (the paper: 20).", "s", 0.0, exclusive=True),
        NumberKey(
            "Ts",
            1e-3,
            "Controller sample period (zero-order hold).",
            "s",
            0.0,
            exclusive=True,
            maximum_key="T",
        ),
        NumberKey(
            "substeps",
            1,
            "RK4 steps of the plant per sample.",
            minimum=1,
            maximum=MAX_SUBSTEPS,
            integer=True,
        ),
    )
}
"""The numeric keys of ``[simulation]``, by name (``tail_start`` defaults to T/2, a rule, and
``reference`` is not a number: both are declared in the schema)."""
