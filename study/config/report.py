"""The ``[report]`` table of a study config: how the report of the study is written.

==============  ==========================================================================
key             meaning
==============  ==========================================================================
title           the report's title (default ``"Study report: <study name>"``)
reference       the controller label the paired comparisons are made against (default: the
                first controller of the study)
equivalence     practical-equivalence margin: a paired median ratio within 1 ± this is a
                tie (default 0.01, in [0, 0.5))
within_cell     names of ``[axes]`` entries whose values are repeats within one
                independent unit (e.g. ``["initial_angles"]``), not independent
                scenarios (default: none)
==============  ==========================================================================

The table changes no run: it is recorded in the manifest (:mod:`study.store.manifest_record`) and
read back by :mod:`reports.data.manifest`; a manifest without it gets :func:`default_report`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from study.config.validation import Where, check_list, check_string, check_table, check_unique

__all__ = [
    "DEFAULT_EQUIVALENCE",
    "MAX_EQUIVALENCE",
    "REPORT_KEYS",
    "ReportConfig",
    "default_report",
    "parse_report",
]

REPORT_KEYS = ("title", "reference", "equivalence", "within_cell")
"""Keys of the ``[report]`` table."""
DEFAULT_EQUIVALENCE = 0.01
"""Default practical-equivalence margin (±1 %)."""
MAX_EQUIVALENCE = 0.5
"""The margin is below this (a ratio within 1 ± 0.5 is no longer "practically equal")."""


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
        Practical-equivalence margin, in [0, 0.5).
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
    title = check_string(where.key("title"), table.get("title", default.title))
    reference = default.reference
    if "reference" in table:
        reference = check_string(where.key("reference"), table["reference"])
        if reference not in labels:
            raise where.key("reference").error(
                reference, f"a controller label of the study ({', '.join(map(repr, labels))})"
            )
    equivalence = _margin(where.key("equivalence"), table.get("equivalence", DEFAULT_EQUIVALENCE))
    within = tuple(
        _axis(where.key("within_cell").index(i), item, axes)
        for i, item in enumerate(
            check_list(where.key("within_cell"), table.get("within_cell", []), non_empty=False)
        )
    )
    check_unique(where.key("within_cell"), within)
    return ReportConfig(title, reference, equivalence, within)


def _margin(where: Where, value: Any) -> float:
    rule = f"a number ≥ 0 and < {MAX_EQUIVALENCE:g} (a ratio margin: 0.01 is ±1 %)"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(value, rule)
    number = float(value)
    if math.isnan(number) or not 0.0 <= number < MAX_EQUIVALENCE:
        raise where.error(value, rule)
    return number


def _axis(where: Where, value: Any, axes: Sequence[str] | None) -> str:
    name = check_string(where, value)
    if axes is None:
        raise where.error(name, "no entry: the study has no [axes] table")
    if name not in axes:
        listed = ", ".join(map(repr, axes)) if axes else "none"
        raise where.error(name, f"an axis of the study's [axes] ({listed})")
    return name
