"""The ``[report]`` table of a study config: how the report of the study is written.

Its keys — ``title``, ``reference`` (the controller label the paired comparisons are made
against), ``equivalence`` (the practical-equivalence margin) and ``within_cell`` (``[axes]``
entries whose values repeat within one independent unit) — are declared, with their types,
bounds and defaults, in :data:`study.config.declarations.REPORT` (the config reference renders
them).

The table changes no run: it is recorded in the manifest (:mod:`study.store.manifest_record`) and
read back by :mod:`reports.data.manifest`; a manifest without it gets :func:`default_report`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from study.config.declarations import REPORT, declared
from study.config.keys import ListKey, NumberKey, StringKey
from study.config.validation import Where, check_string, check_table, check_unique

__all__ = [
    "DEFAULT_EQUIVALENCE",
    "MAX_EQUIVALENCE",
    "REPORT_KEYS",
    "ReportConfig",
    "default_report",
    "parse_report",
]

REPORT_KEYS = tuple(REPORT)
"""Keys of the ``[report]`` table (:data:`study.config.declarations.REPORT`)."""
_EQUIVALENCE = declared(REPORT, "equivalence", NumberKey)
DEFAULT_EQUIVALENCE = float(_EQUIVALENCE.fixed_default())
"""Default practical-equivalence margin (±1 %), as declared."""
MAX_EQUIVALENCE = float(_EQUIVALENCE.maximum or 0.0)
"""The margin is below this (a ratio within 1 ± 0.5 is no longer "practically equal"), as
declared."""


@dataclass(frozen=True)
class ReportConfig:
    """``[report]``: the report's title, reference controller, equivalence margin, units.

    Attributes
    ----------
    title : str
        Title of the report.
    reference : str
        Controller label the paired comparisons are made against.
    equivalence : float
        Practical-equivalence margin (its bounds: the declaration).
    within_cell : tuple of str
        ``[axes]`` names whose values repeat within one independent unit.
    """

    title: str
    reference: str
    equivalence: float = DEFAULT_EQUIVALENCE
    within_cell: tuple[str, ...] = ()


def default_report(name: str, labels: Sequence[str]) -> ReportConfig:
    """The ``[report]`` of a study named ``name`` whose controllers are ``labels``.

    Parameters
    ----------
    name : str
        The study's name.
    labels : sequence of str
        Its controller labels, in config order (the first is the reference; none: ``""``).

    Returns
    -------
    ReportConfig
    """
    return ReportConfig(title=f"Study report: {name}", reference=labels[0] if labels else "")


def parse_report(
    where: Where, value: Any, name: str, labels: Sequence[str], axes: Sequence[str] | None
) -> ReportConfig:
    """Validate ``[report]``.

    Parameters
    ----------
    where : Where
        Location of the table (``report``).
    value : Any
        The table as read from TOML.
    name : str
        The study's name (for the default title).
    labels : sequence of str
        The study's controller labels (the reference must be one of them).
    axes : sequence of str or None
        The names the study's ``[axes]`` table lists (None: the study has no ``[axes]``).

    Returns
    -------
    ReportConfig

    Raises
    ------
    ConfigError
        On an unknown key, a title that is not a string, a reference that is not a
        controller label of the study, a margin outside [0, 0.5), or a ``within_cell`` entry
        that is not an axis of the study's ``[axes]``.
    """
    table = check_table(where, value, REPORT_KEYS)
    default = default_report(name, labels)
    title = declared(REPORT, "title", StringKey).parse(where, table, fallback=default.title)
    reference = default.reference
    if "reference" in table:
        reference = declared(REPORT, "reference", StringKey).parse(where, table)
        if reference not in labels:
            raise where.key("reference").error(
                reference, f"a controller label of the study ({', '.join(map(repr, labels))})"
            )
    equivalence = declared(REPORT, "equivalence", NumberKey).parse(where, table)
    within = tuple(
        _axis(where.key("within_cell").index(i), item, axes)
        for i, item in enumerate(declared(REPORT, "within_cell", ListKey).parse(where, table))
    )
    check_unique(where.key("within_cell"), within)
    return ReportConfig(title, reference, equivalence, within)


def _axis(where: Where, value: Any, axes: Sequence[str] | None) -> str:
    name = check_string(where, value)
    if axes is None:
        raise where.error(name, "no entry: the study has no [axes] table")
    if name not in axes:
        listed = ", ".join(map(repr, axes)) if axes else "none"
        raise where.error(name, f"an axis of the study's [axes] ({listed})")
    return name
