"""The declared layout of a packed parameter vector: named fields, offsets computed once.

A compiled kernel reads its parameters from one float64 vector ``p``. Each vector's header is
declared once as a :class:`ParameterLayout` of named fields (name, length); the offsets follow
from the order. The kernel's module binds each offset to a module-level ``int`` (``_K =
LAYOUT.offset("K")``), which numba freezes as a compile-time constant, so ``p[_K]`` costs what
a literal did. The controller packs its header by name through :meth:`ParameterLayout.pack`,
which checks every field's length, and :meth:`ParameterLayout.unpack` names the values of a
packed vector again (for manifests, docs and tests). Variable-length data (a fuzzy grid, a
rule base's consequents) follows the header and is described by its owner.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Field", "ParameterLayout"]


@dataclass(frozen=True)
class Field:
    """One named field of a layout.

    Attributes
    ----------
    name : str
        Field name (as the controller's parameters name it).
    length : int
        Number of float64 slots.
    offset : int
        Index of the first slot in the packed vector.
    """

    name: str
    length: int
    offset: int

    @property
    def stop(self) -> int:
        """Index after the last slot."""
        return self.offset + self.length


class ParameterLayout:
    """The header of a packed parameter vector: fields in order, each with its length.

    Parameters
    ----------
    owner : str
        Whose vector it is (named in errors, e.g. ``"afsmc"``).
    fields : sequence of (str, int)
        Field names and lengths, in vector order.

    Raises
    ------
    ValueError
        If a name repeats or a length is not a positive integer.
    """

    def __init__(self, owner: str, fields: Sequence[tuple[str, int]]) -> None:
        self.owner = owner
        placed: dict[str, Field] = {}
        offset = 0
        for name, length in fields:
            if name in placed:
                raise ValueError(f"{owner} layout: field {name!r} declared twice")
            if not isinstance(length, int) or isinstance(length, bool) or length < 1:
                raise ValueError(
                    f"{owner} layout.{name}: got length {length!r}, expected an integer ≥ 1"
                )
            placed[name] = Field(name, length, offset)
            offset += length
        self.fields: tuple[Field, ...] = tuple(placed.values())
        self._by_name = placed
        self.size = offset
        """Length of the header (the first offset after it)."""

    def __repr__(self) -> str:
        inside = ", ".join(f"{f.name}[{f.length}]@{f.offset}" for f in self.fields)
        return f"ParameterLayout({self.owner!r}: {inside}; size {self.size})"

    def field(self, name: str) -> Field:
        """The field ``name``.

        Raises
        ------
        KeyError
            If the layout has no such field (the known ones are named).
        """
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(
                f"{self.owner} layout: no field {name!r}, expected one of "
                f"{', '.join(self._by_name)}"
            ) from None

    def offset(self, name: str) -> int:
        """Index of field ``name``'s first slot (a plain int, for compiled code)."""
        return int(self.field(name).offset)

    def pack(self, values: Mapping[str, Any]) -> np.ndarray:
        """The header as a new float64 vector, every field from ``values`` by name.

        Parameters
        ----------
        values : mapping
            Field name → a number (length 1) or anything with as many numbers as the field's
            length (flattened in C order, e.g. a 2×2 gain row by row).

        Returns
        -------
        ndarray, shape (size,)

        Raises
        ------
        ValueError
            If a field is missing or unknown, or a value has the wrong number of entries or
            is not numeric (naming the field, the value and the expected length).
        """
        unknown = sorted(set(values) - set(self._by_name))
        missing = [f.name for f in self.fields if f.name not in values]
        if unknown or missing:
            raise ValueError(
                f"{self.owner}: packing got fields {', '.join(sorted(values))}, expected "
                f"exactly {', '.join(self._by_name)}"
                + (f" (unknown: {', '.join(unknown)})" if unknown else "")
                + (f" (missing: {', '.join(missing)})" if missing else "")
            )
        out = np.empty(self.size, dtype=np.float64)
        for f in self.fields:
            value = values[f.name]
            try:
                flat = np.asarray(value, dtype=np.float64).ravel()
            except (TypeError, ValueError):
                flat = None
            if flat is None or flat.size != f.length:
                raise ValueError(
                    f"{self.owner}.{f.name}: got {value!r}, expected {f.length} "
                    f"number{'s' if f.length > 1 else ''}"
                )
            out[f.offset : f.stop] = flat
        return out

    def unpack(self, p: np.ndarray) -> dict[str, float | list[float]]:
        """The header of packed vector ``p`` by field name (scalars for length-1 fields).

        Raises
        ------
        ValueError
            If ``p`` is shorter than the header.
        """
        p = np.asarray(p, dtype=np.float64).ravel()
        if p.size < self.size:
            raise ValueError(
                f"{self.owner}: got a vector of {p.size} values, expected at least {self.size}"
            )
        return {
            f.name: float(p[f.offset]) if f.length == 1 else p[f.offset : f.stop].tolist()
            for f in self.fields
        }
