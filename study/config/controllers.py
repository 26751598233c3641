"""The ``[[controllers]]`` of a study config, each checked by building the controller once.

Each entry has ``name`` (a registered controller), optional ``label`` (default: the name),
``params`` (keyword overrides for the controller's factory) and ``sweep``: a table of
parameter lists whose product expands the entry into several controllers. A swept entry's
label may be a template such as ``"afsmc a={adaptation_scale:g}"``; otherwise the swept
values are appended, ``"afsmc[adaptation_scale=10]"``. The controllers one entry expands into
form one *family* (a line of the robustness–effort frontier, :mod:`reports.sections.frontier`),
named by ``family`` (default: the entry's label as written, template and all).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from dataclasses import dataclass, field
from typing import Any

from afsmc.registry import available_controllers, load_failures, make_controller
from study.config.validation import (
    Where,
    check_label,
    check_list,
    check_string,
    check_table,
    did_you_mean,
)

__all__ = ["CONTROLLER_KEYS", "RESERVED_PARAMS", "ControllerEntry", "parse_controllers"]

CONTROLLER_KEYS = ("label", "name", "params", "sweep", "family")
"""Keys of one ``[[controllers]]`` entry."""

RESERVED_PARAMS = {
    "nominal": "the controller's nominal model is an object, not a config value (the study "
    "varies the true plant through axes.mass; model-based controllers take "
    'nominal_model = "paper", "rigid" or "arm")',
    "name": 'the name results carry is the entry\'s label (set label = "...")',
}
"""Factory keywords a config cannot set, and why (the message of the error)."""


@dataclass(frozen=True)
class ControllerEntry:
    """One controller of the study: a label, a registered name and parameter overrides.

    Attributes
    ----------
    label : str
        Label in tables and figures, unique in the study (a swept entry's: one per point).
    name : str
        The registered controller.
    params : dict
        Keyword overrides of the controller's factory, swept values included (default: none).
    family : str
        Names the config entry it came from: every controller of one swept entry shares it
        (default ``""``).
    swept : tuple of str
        The parameters that entry sweeps (default: empty, an entry without a sweep).
    plant_family : str or None
        The family of plants the built controller serves
        (:attr:`afsmc.controller.Controller.plant_family`; default None: any, or not built).
    """

    label: str
    name: str
    params: dict[str, Any] = field(default_factory=dict)
    family: str = ""
    swept: tuple[str, ...] = ()
    plant_family: str | None = None


def parse_controllers(where: Where, value: Any, check: bool) -> tuple[ControllerEntry, ...]:
    """Validate ``[[controllers]]``; with ``check``, against the registry and each factory.

    Parameters
    ----------
    where : Where
        The array's location (``controllers``).
    value : Any
        The array of tables as read from TOML.
    check : bool
        True: each name must be a registered controller that loads, and each controller is
        built once with its params (a value its factory rejects is an error; the entry gets
        the built controller's ``plant_family``). False: the entries' form only.

    Returns
    -------
    tuple of ControllerEntry
        One per controller, in config order, each swept entry expanded in place.
    """
    items = check_list(where, value)
    known = available_controllers() if check else None
    entries: list[ControllerEntry] = []
    seen: dict[str, str] = {}
    for i, item in enumerate(items):
        at = where.index(i)
        table = check_table(at, item, CONTROLLER_KEYS, required=("name",))
        name = check_string(at.key("name"), table["name"])
        if known is not None and name not in known:
            failed = load_failures().get(name)
            raise at.key("name").error(
                name,
                f"a controller that loads ({failed})"
                if failed
                else f"a registered controller: one of {', '.join(known)}"
                f"{did_you_mean(name, known)}",
            )
        params = check_table(at.key("params"), table.get("params", {}), allowed=None)
        for key, why in RESERVED_PARAMS.items():
            if key in params:
                raise at.key(f"params.{key}").error(
                    params[key], f"a parameter of the controller, not {key!r}: {why}"
                )
        for entry in _expand_sweep(at, table, name, params):
            if entry.label in seen:
                raise at.key("label").error(
                    entry.label,
                    f"a label not used by another controller (already used by {seen[entry.label]})",
                )
            seen[entry.label] = at.field
            if check:
                entry = _build_once(at, entry)
            entries.append(entry)
    return tuple(entries)


def _expand_sweep(
    at: Where, table: dict[str, Any], name: str, params: dict[str, Any]
) -> list[ControllerEntry]:
    label = check_label(at.key("label"), table.get("label", name))
    family = check_label(at.key("family"), table.get("family", label))
    if "sweep" not in table:
        return [ControllerEntry(label, name, dict(params), family)]
    sweep = check_table(at.key("sweep"), table["sweep"], allowed=None)
    if not sweep:
        raise at.key("sweep").error(sweep, "a table of parameter lists, e.g. {K = [1, 2]}")
    for key in sweep:
        if key in params:  # which one would win is not obvious: refuse both
            raise at.key(f"sweep.{key}").error(
                sweep[key],
                f"a parameter not also fixed in params (params.{key} = {params[key]!r})",
                problem=f"{key!r} is both in params and in sweep",
            )
    axes = [check_list(at.key(f"sweep.{key}"), values) for key, values in sweep.items()]
    entries = []
    for combo in itertools.product(*axes):
        values = dict(zip(sweep, combo, strict=True))
        if "{" in label:
            try:
                text = label.format(**values)
            except (KeyError, IndexError, ValueError) as exc:
                raise at.key("label").error(
                    label, f"a template naming only swept parameters ({', '.join(sweep)})"
                ) from exc
        else:
            text = label + "[" + ",".join(f"{k}={_fmt(v)}" for k, v in values.items()) + "]"
        check_label(at.key("label"), text)
        entries.append(ControllerEntry(text, name, {**params, **values}, family, tuple(sweep)))
    return entries


def _fmt(value: Any) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:g}"
    return str(value)


def _build_once(at: Where, entry: ControllerEntry) -> ControllerEntry:
    """``entry`` with the plant family of its controller, built once to check its values."""
    try:
        built = make_controller(entry.name, **entry.params)
    except Exception as exc:  # a factory that breaks on a value is that value's fault
        message = str(exc)
        key = getattr(exc, "field", None)  # a ParameterError names its field
        if key not in entry.params:  # a plugin's own error: find the key in its message
            key = next(
                (k for k in sorted(entry.params, key=len, reverse=True) if _names(message, k)),
                None,
            )
        field_at = at.key(f"params.{key}") if key is not None else at.key("params")
        value = entry.params[key] if key is not None else entry.params
        raise field_at.error(
            value, f"a value the {entry.name!r} controller accepts ({message})"
        ) from None
    return dataclasses.replace(entry, plant_family=built.plant_family)


def _names(message: str, key: str) -> bool:
    """True when ``key`` appears in ``message`` as a whole word."""
    return re.search(rf"(?<![\w]){re.escape(key)}(?![\w])", message) is not None
