"""Metric thresholds: the TOML format, parsed and validated completely before any check.

A thresholds file holds an optional ``study`` name (the study the bounds were set for) and a
list of ``[[check]]`` tables::

    study = "smoke"

    [[check]]
    name = "afsmc tracks the nominal reference"
    controller = "afsmc"                 # a label, or a list of labels
    where = { disturbance = "none", m1_factor = { min = 0.9, max = 1.1 } }
    metric = "rms_tail"
    aggregate = "median"                 # median | mean | min | max | rate | ratio
    max = 0.02                           # bound(s): min and/or max
    measured = 0.0101                    # the value measured when the bound was set
    margin = "2x the measured value"     # how the bound was derived from it

``where`` selects runs by column: a value means equality, a list means membership, a table
``{min, max}`` an inclusive range. ``rate`` is the mean of a boolean metric (``success`` by
default), i.e. a success rate. ``ratio`` divides the aggregate ``of`` (median by default) of
``controller``'s runs by that of ``versus``'s runs, both selected by ``where``. Each check
needs ``min_runs`` selected runs (default 1) or it fails.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from study.config.validation import ConfigError, read_text_file
from study.errors import UsageError
from study.store.folder import BOOLEAN_COLUMNS

__all__ = [
    "AGGREGATES",
    "DEFAULT_THRESHOLDS",
    "THRESHOLDS_DIR",
    "Threshold",
    "ThresholdError",
    "ThresholdFile",
    "load_thresholds",
    "parse_thresholds",
]

THRESHOLDS_DIR = Path(__file__).parent.parent / "thresholds"
"""One thresholds file per study: ``thresholds/<study name>.toml``."""
DEFAULT_THRESHOLDS = THRESHOLDS_DIR / "smoke.toml"
AGGREGATES = ("median", "mean", "min", "max", "rate", "ratio")
_INNER = ("median", "mean", "min", "max", "rate")
_KEYS = (
    "name",
    "description",
    "controller",
    "versus",
    "where",
    "metric",
    "aggregate",
    "of",
    "min",
    "max",
    "measured",
    "margin",
    "min_runs",
)
_TOP = ("study", "description", "check")


class ThresholdError(UsageError):
    """A bad thresholds file; the message names the file, the entry, the field and the value.

    The message reads ``"<file>: <entry>, field '<field>': got <value!r>, expected
    <expected>"`` (without the entry when it is empty).

    Parameters
    ----------
    file : str
        The thresholds file.
    entry : str
        The entry, e.g. ``"check[0] (name)"``; empty for a top-level key or the file itself.
    field : str
        The field (a key of the entry, ``where.<column>``, ``TOML syntax``, ...).
    value : Any
        The value found.
    expected : str
        What was expected instead.

    Attributes
    ----------
    file : str
        As given.
    entry : str
        As given.
    field : str
        As given.
    value : Any
        As given.
    """

    def __init__(self, file: str, entry: str, field: str, value: Any, expected: str) -> None:
        self.file, self.entry, self.field, self.value = file, entry, field, value
        where = f"{entry}, field {field!r}" if entry else f"field {field!r}"
        super().__init__(f"{file}: {where}: got {value!r}, expected {expected}")


@dataclass(frozen=True)
class Threshold:
    """One validated check (see the module docstring for the fields).

    Attributes
    ----------
    name : str
        The check's name (unique in its file).
    metric : str
        The metric column aggregated (``success`` by default for ``rate``).
    aggregate : str
        One of :data:`AGGREGATES`.
    controllers : tuple of str
        The labels whose runs are selected (the file's ``controller``); empty: every run.
    versus : tuple of str
        The labels of a ratio's denominator runs; empty unless ``aggregate`` is ``"ratio"``.
    where : dict
        Column → selection: a value (equality), a list (membership) or ``{min, max}``
        (inclusive range).
    of : str
        The aggregate on each side of a ratio (default ``"median"``).
    min : float or None
        Lower bound (None: none).
    max : float or None
        Upper bound (None: none).
    measured : float or None
        The value measured when the bound was set (None: not recorded).
    margin : str
        How the bound was derived from the measured value.
    description : str
        Free text.
    min_runs : int
        Runs that must be selected, or the check fails (default 1).
    entry : str
        The entry in error messages, ``"check[<index>] (<name>)"``.
    """

    name: str
    metric: str
    aggregate: str
    controllers: tuple[str, ...] = ()
    versus: tuple[str, ...] = ()
    where: dict[str, Any] = field(default_factory=dict)
    of: str = "median"
    min: float | None = None
    max: float | None = None
    measured: float | None = None
    margin: str = ""
    description: str = ""
    min_runs: int = 1
    entry: str = ""

    def bound_text(self) -> str:
        """The bound as text: '≥ a', '≤ b' or 'in [a, b]'."""
        if self.min is not None and self.max is not None:
            return f"in [{self.min:.4g}, {self.max:.4g}]"
        return f"≥ {self.min:.4g}" if self.min is not None else f"≤ {self.max:.4g}"


@dataclass(frozen=True)
class ThresholdFile:
    """A validated thresholds file: its path, the study it was set for, its checks.

    Attributes
    ----------
    file : str
        Its path (the name given to :func:`parse_thresholds`).
    study : str or None
        The study the bounds were set for (None: the file names none).
    checks : tuple of Threshold
        Its checks, in file order.
    """

    file: str
    study: str | None
    checks: tuple[Threshold, ...]


def _number(file: str, entry: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ThresholdError(file, entry, key, value, "a finite number")
    return float(value)


def _labels(file: str, entry: str, key: str, value: Any) -> tuple[str, ...]:
    items = value if isinstance(value, list) else [value]
    if not items or not all(isinstance(v, str) and v for v in items):
        raise ThresholdError(file, entry, key, value, "a controller label or a list of labels")
    return tuple(items)


def _where(file: str, entry: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ThresholdError(file, entry, "where", value, "a table {column = selection}")
    for column, selection in value.items():
        key = f"where.{column}"
        if isinstance(selection, dict):
            unknown = set(selection) - {"min", "max"}
            if unknown or not selection:
                raise ThresholdError(file, entry, key, selection, "a range {min = a, max = b}")
            bounds = [_number(file, entry, f"{key}.{k}", v) for k, v in selection.items()]
            if len(bounds) == 2 and selection["min"] > selection["max"]:
                raise ThresholdError(file, entry, key, selection, "min ≤ max")
        elif isinstance(selection, list):
            if not selection or not all(isinstance(v, (str, int, float)) for v in selection):
                raise ThresholdError(file, entry, key, selection, "a non-empty list of values")
        elif not isinstance(selection, (str, int, float, bool)):
            raise ThresholdError(file, entry, key, selection, "a value, a list or {min, max}")
    return dict(value)


def _check(file: str, index: int, table: Any) -> Threshold:
    entry = f"check[{index}]"
    if not isinstance(table, dict):
        raise ThresholdError(file, entry, "check", table, "a table ([[check]])")
    name = table.get("name")
    if not isinstance(name, str) or not name.strip():
        raise ThresholdError(file, entry, "name", name, "a non-empty string")
    entry = f"check[{index}] ({name})"
    unknown = sorted(set(table) - set(_KEYS))
    if unknown:
        raise ThresholdError(
            file, entry, unknown[0], table[unknown[0]], f"no such field (known: {', '.join(_KEYS)})"
        )
    aggregate = table.get("aggregate")
    if aggregate not in AGGREGATES:
        raise ThresholdError(file, entry, "aggregate", aggregate, f"one of {', '.join(AGGREGATES)}")
    metric = table.get("metric", "success" if aggregate == "rate" else None)
    if not isinstance(metric, str) or not metric:
        raise ThresholdError(file, entry, "metric", metric, "a metric column name")
    of = table.get("of", "median")
    if of not in _INNER:
        raise ThresholdError(file, entry, "of", of, f"one of {', '.join(_INNER)}")
    if "rate" in (aggregate, table.get("of")) and metric not in BOOLEAN_COLUMNS:
        raise ThresholdError(
            file,
            entry,
            "metric",
            metric,
            f"a boolean metric for a rate (one of {', '.join(BOOLEAN_COLUMNS)})",
        )
    if aggregate == "ratio" and "versus" not in table:
        raise ThresholdError(
            file, entry, "versus", None, "the denominator controller(s) of a ratio"
        )
    if aggregate != "ratio" and ("versus" in table or "of" in table):
        key = "versus" if "versus" in table else "of"
        raise ThresholdError(
            file, entry, key, table[key], "no such field unless aggregate = 'ratio'"
        )
    bounds = {k: _number(file, entry, k, table[k]) for k in ("min", "max") if k in table}
    if not bounds:
        raise ThresholdError(file, entry, "min/max", None, "a bound: min, max or both")
    if len(bounds) == 2 and bounds["min"] > bounds["max"]:
        raise ThresholdError(file, entry, "min", bounds["min"], f"≤ max = {bounds['max']}")
    min_runs = table.get("min_runs", 1)
    if isinstance(min_runs, bool) or not isinstance(min_runs, int) or min_runs < 1:
        raise ThresholdError(file, entry, "min_runs", min_runs, "an integer ≥ 1")
    for key in ("margin", "description"):
        if not isinstance(table.get(key, ""), str):
            raise ThresholdError(file, entry, key, table[key], "a string")
    return Threshold(
        name=name,
        metric=metric,
        aggregate=aggregate,
        controllers=_labels(file, entry, "controller", table["controller"])
        if "controller" in table
        else (),
        versus=_labels(file, entry, "versus", table["versus"]) if "versus" in table else (),
        where=_where(file, entry, table.get("where", {})),
        of=of,
        min=bounds.get("min"),
        max=bounds.get("max"),
        measured=_number(file, entry, "measured", table["measured"])
        if "measured" in table
        else None,
        margin=table.get("margin", ""),
        description=table.get("description", ""),
        min_runs=min_runs,
        entry=entry,
    )


def parse_thresholds(text: str, file: str = "<thresholds>") -> ThresholdFile:
    """Validate thresholds ``text``; ``file`` names it in error messages.

    Parameters
    ----------
    text : str
        The TOML text of a thresholds file (module docstring).
    file : str, optional
        The file's name in error messages and in the result (default ``"<thresholds>"``).

    Returns
    -------
    ThresholdFile
        The study and the validated checks.

    Raises
    ------
    ThresholdError
        On malformed TOML or the first invalid entry (file, entry, field, value, expectation).
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ThresholdError(file, "", "TOML syntax", str(exc), "valid TOML") from None
    unknown = sorted(set(data) - set(_TOP))
    if unknown:
        raise ThresholdError(
            file,
            "",
            unknown[0],
            data[unknown[0]],
            f"no such top-level key (known: {', '.join(_TOP)})",
        )
    study = data.get("study")
    if study is not None and not isinstance(study, str):
        raise ThresholdError(file, "", "study", study, "a study name")
    entries = data.get("check", [])
    if not isinstance(entries, list) or not entries:
        raise ThresholdError(file, "", "check", entries, "at least one [[check]] table")
    checks = tuple(_check(file, i, table) for i, table in enumerate(entries))
    seen: set[str] = set()
    for check in checks:
        if check.name in seen:
            raise ThresholdError(file, check.entry, "name", check.name, "a name used once")
        seen.add(check.name)
    return ThresholdFile(file=file, study=study, checks=checks)


def load_thresholds(path: str | Path = DEFAULT_THRESHOLDS) -> ThresholdFile:
    """Read and validate a thresholds file (default: the packaged ``smoke.toml``).

    Parameters
    ----------
    path : str or Path, optional
        The thresholds file (default: :data:`DEFAULT_THRESHOLDS`, the packaged
        ``thresholds/smoke.toml``).

    Returns
    -------
    ThresholdFile
        Its study and its validated checks (:func:`parse_thresholds`).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ThresholdError
        If it is not a valid thresholds file (too large, not UTF-8: the byte offset named).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such thresholds file")
    try:
        text = read_text_file(path)
    except ConfigError as exc:
        raise ThresholdError(str(path), "", exc.field, exc.value, exc.expected) from None
    return parse_thresholds(text, file=str(path))
