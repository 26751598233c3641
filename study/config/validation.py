"""Checks for study configs: one error that names the file, the field, the value and the rule.

Every check takes a :class:`Where` (the file name and the dotted path of the field, e.g.
``axes.mass.m1[2]``) and raises :class:`ConfigError` on the first problem, so a bad config
fails before any run with a single line such as::

    study.toml: axes.mass.m1[2]: got -1.0, expected a number > 0

The limits (what a run, a config or a label may be) are stated here:

=======================  =================================================================
:data:`MAX_FILE_BYTES`   a config or thresholds file (UTF-8; a bad byte is named by offset)
:data:`MAX_SAMPLES`      samples per run, T / Ts (each is stored for the nominal run)
:data:`MAX_SUBSTEPS`     RK4 steps per sample
:data:`MAX_RK4_STEPS`    RK4 steps per run, T / Ts × substeps
:data:`MAX_AXIS_VALUES`  values of one axis (a ``{start, stop, num}`` list, a product)
:data:`MAX_RUNS`         runs of a study without ``--max-runs``; also ``[sampling] n``
:data:`MAX_COMPONENTS`   sinusoids summed into a noise disturbance
:data:`MAX_SEED`         a study, noise or sampling seed (stored in an int64 column)
:data:`MAX_TUNE_SEED`    a tuning seed (Optuna's samplers seed numpy's MT19937: 32 bits)
:data:`MAX_LABEL`        characters of a name or label; :data:`MAX_TEXT` of a description
=======================  =================================================================

Labels end up in figures: one with an even number of unescaped ``$`` is matplotlib mathtext
and must parse (:func:`check_label`); write ``\\$`` for a literal dollar sign.
"""

from __future__ import annotations

import difflib
import math
import stat
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from study.errors import UsageError

__all__ = [
    "MAX_AXIS_VALUES",
    "MAX_COMPONENTS",
    "MAX_FILE_BYTES",
    "MAX_LABEL",
    "MAX_RK4_STEPS",
    "MAX_RUNS",
    "MAX_SAMPLES",
    "MAX_SEED",
    "MAX_SUBSTEPS",
    "MAX_TEXT",
    "MAX_TUNE_SEED",
    "ConfigError",
    "Where",
    "check_bool",
    "check_int",
    "check_label",
    "check_list",
    "check_number",
    "check_number_list",
    "check_pair",
    "check_run_length",
    "check_string",
    "check_table",
    "check_unique",
    "did_you_mean",
    "parse_toml",
    "read_text_file",
]

MAX_FILE_BYTES = 1_000_000
MAX_SAMPLES = 2_000_000
MAX_SUBSTEPS = 10_000
MAX_RK4_STEPS = 100_000_000
MAX_AXIS_VALUES = 10_000
MAX_LABEL = 200
MAX_TEXT = 10_000
MAX_RUNS = 50_000
"""Largest matrix ``afsmc-study run`` accepts without ``--max-runs`` (default.toml: a few
hundred runs; 50,000 runs of 20 s take about a day on 8 cores)."""
MAX_COMPONENTS = 512
"""Most sinusoids in a noise disturbance (the default is 64; each costs every RK4 stage)."""
MAX_SEED = 2**63 - 1
"""Largest study, noise or sampling seed: a seed is stored in an int64 column (the metrics
table's ``noise_seed``)."""
MAX_TUNE_SEED = 2**32 - 1
"""Largest tuning seed (``[tune] seeds``): Optuna's samplers seed numpy's MT19937, which takes
32 bits."""


def show(value: Any, limit: int = 120) -> str:
    """A short ``repr`` of a config value for error messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class ConfigError(UsageError):
    """A study config is invalid; the message names the file, field, value and expectation.

    The message is ``"<file>: <field>: <problem>, expected <expected>"``.

    Parameters
    ----------
    file : str
        Config file name.
    field : str
        Dotted path of the offending field (e.g. ``axes.mass.m1[2]``).
    value : Any
        The offending value.
    expected : str
        What the field should have held.
    problem : str or None, optional
        What is wrong, in words (default None: ``"got <value>"``, a short ``repr``).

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
    """Location of a value in a config: file name and dotted field path.

    Attributes
    ----------
    file : str
        The config file name.
    field : str
        The dotted path of the field, e.g. ``axes.mass.m1[2]`` (empty: the top level, which
        an error names ``(top level)``).
    """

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


def did_you_mean(given: object, known: Iterable[str]) -> str:
    """``"; did you mean 'controllers'?"`` for the known name closest to ``given``, or ``""``.

    Parameters
    ----------
    given : object
        The name written (compared as ``str(given)``).
    known : iterable of str
        The names allowed.

    Returns
    -------
    str
        The hint for the closest known name (:func:`difflib.get_close_matches`), or ``""``
        when none is close.
    """
    close = difflib.get_close_matches(str(given), list(known), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def check_table(
    where: Where, value: Any, allowed: Iterable[str] | None, required: Iterable[str] = ()
) -> dict[str, Any]:
    """A table (dict) whose keys are all in ``allowed`` (None: any) and include ``required``.

    Parameters
    ----------
    where : Where
        The table's location (an unknown or missing key is named inside it).
    value : Any
        The value as read from TOML.
    allowed : iterable of str or None
        The keys allowed (None: any key).
    required : iterable of str, optional
        The keys that must be present (default: none).

    Returns
    -------
    dict
        ``value`` itself, checked.
    """
    if not isinstance(value, dict):
        keys = "" if allowed is None else f" with keys among {', '.join(allowed)}"
        raise where.error(value, f"a table{keys}")
    allowed = tuple(value if allowed is None else allowed)
    for key in value:
        if key not in allowed:
            raise where.key(key).error(
                value[key],
                f"one of the keys {', '.join(allowed)}{did_you_mean(key, allowed)}",
                problem=f"unknown key {key!r} (value {show(value[key])})",
            )
    for key in required:
        if key not in value:
            raise where.key(key).error(
                None, f"this key in {where.field or 'the config'}", problem="missing"
            )
    return value


def check_number(
    where: Where,
    value: Any,
    *,
    minimum: float | None = None,
    exclusive: bool = False,
    maximum: float | None = None,
    allow_inf: bool = False,
    exclusive_max: bool = False,
) -> float:
    """A real number (int or float, not bool), finite unless ``allow_inf``, within bounds.

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML.
    minimum : float or None, optional
        Lower bound (default None: none).
    exclusive : bool, optional
        True excludes ``minimum`` itself (default False).
    maximum : float or None, optional
        Upper bound (default None: none).
    allow_inf : bool, optional
        True accepts an infinite value within the bounds (default False); NaN is always
        refused.
    exclusive_max : bool, optional
        True excludes ``maximum`` itself (default False).

    Returns
    -------
    float
        The value as a float.
    """
    rule = "a number"
    if minimum is not None:
        rule += f" {'>' if exclusive else '≥'} {minimum:g}"
    if maximum is not None:
        below = "<" if exclusive_max else "≤"
        rule += f" {below} {maximum:g}" if minimum is None else f" and {below} {maximum:g}"
    if allow_inf:
        rule += " (inf allowed)"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(value, rule)
    number = float(value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        raise where.error(value, rule)
    if minimum is not None and (number <= minimum if exclusive else number < minimum):
        raise where.error(value, rule)
    if maximum is not None and (number >= maximum if exclusive_max else number > maximum):
        raise where.error(value, rule)
    return number


def check_int(
    where: Where, value: Any, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """An integer (not bool) ≥ ``minimum`` and ≤ ``maximum``.

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML.
    minimum : int or None, optional
        Smallest value allowed (default None: no lower bound).
    maximum : int or None, optional
        Largest value allowed (default None: no upper bound).

    Returns
    -------
    int
        The value.
    """
    rule = "an integer" + (f" ≥ {minimum}" if minimum is not None else "")
    if maximum is not None:
        rule += f" and ≤ {maximum:,}" if minimum is not None else f" ≤ {maximum:,}"
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(value, rule)
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise where.error(value, rule)
    return value


def check_bool(where: Where, value: Any) -> bool:
    """A boolean (true / false).

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML.

    Returns
    -------
    bool
        The value.
    """
    if not isinstance(value, bool):
        raise where.error(value, "true or false")
    return value


def check_string(
    where: Where, value: Any, *, non_empty: bool = True, max_length: int = MAX_LABEL
) -> str:
    """A string of at most ``max_length`` characters, non-empty by default.

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML.
    non_empty : bool, optional
        True (default) refuses an empty or whitespace-only string.
    max_length : int, optional
        Most characters allowed (default :data:`MAX_LABEL`).

    Returns
    -------
    str
        The value, unchanged.
    """
    rule = ("a non-empty string" if non_empty else "a string") + f" of ≤ {max_length:,} characters"
    if not isinstance(value, str) or (non_empty and not value.strip()):
        raise where.error(value, rule)
    if len(value) > max_length:
        raise where.error(value, rule, problem=f"got {len(value):,} characters ({show(value, 40)})")
    return value


def check_label(where: Where, value: Any) -> str:
    """A label for tables and figures: a short string that matplotlib can render.

    A label with an even, non-zero number of unescaped ``$`` is mathtext (as matplotlib
    reads it) and must parse; otherwise it is drawn literally.

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML: a non-empty string of at most :data:`MAX_LABEL`
        characters (:func:`check_string`).

    Returns
    -------
    str
        The label, unchanged.
    """
    label = check_string(where, value)
    if (label.count("$") - label.count(r"\$")) % 2 == 0 and "$" in label.replace(r"\$", ""):
        from matplotlib.mathtext import MathTextParser

        try:
            MathTextParser("path").parse(label)
        except ValueError as exc:
            first = str(exc).strip().splitlines()[-1] if str(exc).strip() else "parse error"
            raise where.error(
                label,
                "a label matplotlib can render (escape a literal $ as "
                f"\\$); mathtext says: {first}",
            ) from None
    return label


def check_unique(where: Where, values: Iterable[Any]) -> None:
    """Every item of ``values`` differs from the earlier ones (the ``i``-th is ``where[i]``).

    Parameters
    ----------
    where : Where
        The list's location; a repeated item is named as ``where.index(i)``.
    values : iterable
        The items (hashable), compared by equality.
    """
    seen: dict[Any, int] = {}
    for i, item in enumerate(values):
        if item in seen:
            raise where.index(i).error(
                item, f"a value not already in {where.field} (it repeats item {seen[item]})"
            )
        seen[item] = i


def check_run_length(where: Where, T: float, Ts: float, substeps: int = 1) -> None:
    """A run of duration ``T`` at sample period ``Ts`` is within the stated limits.

    The limits are :data:`MAX_SAMPLES` samples (T / Ts) and :data:`MAX_RK4_STEPS` RK4 steps
    (T / Ts × substeps) per run.

    Parameters
    ----------
    where : Where
        The location the error names (its value: ``Ts`` for too many samples, ``substeps``
        for too many RK4 steps).
    T : float
        Duration of the run, s.
    Ts : float
        Sample period, s.
    substeps : int, optional
        RK4 steps per sample (default 1).
    """
    samples = T / Ts
    if samples > MAX_SAMPLES:
        raise where.error(
            Ts,
            f"a sample period giving ≤ {MAX_SAMPLES:,} samples per run "
            f"(T / Ts = {samples:.3g} with T = {T:g})",
        )
    if substeps * samples > MAX_RK4_STEPS:
        raise where.error(
            substeps,
            f"≤ {MAX_RK4_STEPS:,} RK4 steps per run (T / Ts × substeps = {substeps * samples:.3g})",
        )


def read_text_file(path: Path) -> str:
    """The text of a UTF-8 file of at most :data:`MAX_FILE_BYTES`.

    Parameters
    ----------
    path : Path
        The file (its name is the ``file`` of the errors).

    Returns
    -------
    str
        The file's text, decoded as UTF-8.

    Raises
    ------
    ConfigError
        If it is not a regular file (a folder, a device such as ``/dev/zero``), is larger
        (read at most :data:`MAX_FILE_BYTES` + 1 bytes, whatever its size reads), or is not
        UTF-8 (the message names the byte offset).
    FileNotFoundError
        If it does not exist.
    """
    status = path.stat()
    if not stat.S_ISREG(status.st_mode):
        kind = "a folder" if stat.S_ISDIR(status.st_mode) else "not a regular file"
        raise ConfigError(
            str(path), "(file)", str(path), "a regular text file", problem=f"this is {kind}"
        )
    size = status.st_size
    with path.open("rb") as stream:
        data = stream.read(MAX_FILE_BYTES + 1)
    size = max(size, len(data))
    if size > MAX_FILE_BYTES:
        raise ConfigError(
            str(path),
            "(file size)",
            size,
            f"a file of ≤ {MAX_FILE_BYTES:,} bytes",
            problem=f"got {size:,} bytes",
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            str(path),
            "(encoding)",
            f"byte {exc.start}",
            "a UTF-8 text file",
            problem=f"byte {exc.start} (0x{data[exc.start]:02x}) is not UTF-8",
        ) from None


def parse_toml(text: str, file: str) -> dict[str, Any]:
    """``tomllib.loads(text)``, a too deeply nested document as a :class:`ConfigError`.

    Parameters
    ----------
    text : str
        The TOML document.
    file : str
        The file name the error names.

    Returns
    -------
    dict
        The document's top-level table.

    Raises
    ------
    tomllib.TOMLDecodeError
        On malformed TOML (each caller words its own message).
    ConfigError
        If the nesting exhausts the parser's recursion (e.g. 100,000 brackets).
    """
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise ConfigError(
            file, "TOML syntax", "", "valid TOML of modest nesting", problem="nesting too deep"
        ) from None


def check_list(where: Where, value: Any, *, non_empty: bool = True) -> list[Any]:
    """A list (TOML array), non-empty by default.

    Parameters
    ----------
    where : Where
        The value's location (named in the error).
    value : Any
        The value as read from TOML.
    non_empty : bool, optional
        True (default) refuses an empty list.

    Returns
    -------
    list
        ``value`` itself (its items are the caller's to check).
    """
    if not isinstance(value, list):
        raise where.error(value, "a list" + (" with at least one item" if non_empty else ""))
    if non_empty and not value:
        raise where.error(value, "a non-empty list")
    return value


def check_pair(where: Where, value: Any, **bounds: Any) -> tuple[float, float]:
    """Two numbers ``[a, b]``; a single number is used for both.

    Parameters
    ----------
    where : Where
        The value's location (an item is named as ``where.index(i)``).
    value : Any
        The value as read from TOML: a number or a list of two numbers.
    **bounds
        Keyword arguments of :func:`check_number` (``minimum``, ``exclusive``, ``maximum``,
        ``allow_inf``, ``exclusive_max``), applied to each number.

    Returns
    -------
    first : float
        ``a`` (or the single number).
    second : float
        ``b`` (or the single number again).
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        number = check_number(where, value, **bounds)
        return number, number
    if not isinstance(value, list) or len(value) != 2:
        raise where.error(value, "a number or a list of two numbers")
    first = check_number(where.index(0), value[0], **bounds)
    second = check_number(where.index(1), value[1], **bounds)
    return first, second


def check_number_list(where: Where, value: Any, **bounds: Any) -> tuple[float, ...]:
    """A non-empty list of numbers, or a table ``{start, stop, num}`` of evenly spaced ones.

    Parameters
    ----------
    where : Where
        The value's location (an item or key is named inside it).
    value : Any
        The value as read from TOML: a list of numbers, or a table of ``start``, ``stop``
        and ``num`` (an integer from 1 to :data:`MAX_AXIS_VALUES`).
    **bounds
        Keyword arguments of :func:`check_number` (``minimum``, ``exclusive``, ``maximum``,
        ``allow_inf``, ``exclusive_max``), applied to each number of a list, or to ``start``
        and ``stop`` of a table.

    Returns
    -------
    tuple of float
        The numbers; for a table, ``num`` evenly spaced values from ``start`` to ``stop``
        inclusive, each rounded to 12 decimals (``(start,)`` for ``num = 1``).
    """
    if isinstance(value, dict):
        table = check_table(where, value, ("start", "stop", "num"), ("start", "stop", "num"))
        start = check_number(where.key("start"), table["start"], **bounds)
        stop = check_number(where.key("stop"), table["stop"], **bounds)
        num = check_int(where.key("num"), table["num"], minimum=1)
        if num > MAX_AXIS_VALUES:
            raise where.key("num").error(num, f"an integer ≥ 1 and ≤ {MAX_AXIS_VALUES:,}")
        if num == 1:
            return (start,)
        step = (stop - start) / (num - 1)
        return tuple(round(start + i * step, 12) for i in range(num))
    items = check_list(where, value)
    return tuple(check_number(where.index(i), item, **bounds) for i, item in enumerate(items))
