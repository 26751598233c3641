"""``tuned.toml``: one chosen point per tuned controller, and ``afsmc-study run --params``.

Rule for the chosen point (:func:`choose_points`): the effort budget is the test-set TV(u)
of the ``budget_controller``'s paper-gain point (by default the AFSMC with the paper's §6
values). Among a controller's Pareto points (Pareto on the training set) without a failed
test run and with test TV(u) ≤ budget, the one with the lowest test tail RMS is chosen
(``within_budget = true``); when none qualifies, the Pareto point with the lowest test TV(u)
is chosen and marked ``within_budget = false``. If the paper-gain point itself fails a test
run, its mean TV(u) holds a penalty and means nothing: there is no budget
(``budget_tv = nan``) and each choice is the lowest test tail RMS among the Pareto points
without a failed test run (``within_budget = false``).

``afsmc-study run CONFIG --params tuned.toml`` (:func:`apply_tuned`) merges each
``[controllers."<label>"].params`` table over the params of one controller entry of the
config: the entry with exactly that **label** (so ``afsmc`` does not touch
``afsmc-noadapt``); if no entry has that label, the only entry whose registered ``name`` is
the file's ``name`` (e.g. ``sta-smc`` → ``"sta-smc (Levant gains)"``). The entry's ``name``
must equal the file's ``name``. Every entry that receives tuned parameters is relabelled
``"<label> [tuned]"``, so no table or figure passes tuned gains off as the paper's; the
params, hence the run ids, change, and the tuned file's text is appended to the config text
kept in the results' manifest. A tuned controller matching no entry (or several by name), a
name mismatch or a parameter the controller rejects is a :class:`ConfigError` naming the
tuned file, the field and the value.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from afsmc.registry import make_controller
from study.config import StudyConfig
from study.validation import (
    ConfigError,
    Where,
    check_number,
    check_string,
    check_table,
    read_text_file,
)

if TYPE_CHECKING:
    from study.tune_config import TuneConfig

__all__ = ["RULE", "TUNED_SUFFIX", "apply_tuned", "choose_points", "read_tuned", "write_tuned"]

RULE = (
    "lowest test tail RMS among the Pareto points with no failed test run and test TV(u) "
    "<= the budget controller's paper-gain test TV(u); else the lowest test TV(u); with no "
    "budget (the paper-gain point fails a test run) the lowest test tail RMS of those that "
    "hold"
)


TUNED_SUFFIX = " [tuned]"
"""Appended to the label of every controller entry that receives tuned parameters."""


def choose_points(table: pd.DataFrame, budget_controller: str) -> pd.DataFrame:
    """Add ``chosen`` and ``within_budget`` columns to a tune table (module docstring rule)."""
    out = table.copy()
    out["chosen"] = False
    out["within_budget"] = False
    paper = out[(out["controller"] == budget_controller) & (out["kind"] == "paper")]
    held = len(paper) == 1 and paper["test_failures"].iloc[0] == 0
    budget = float(paper["test_tv"].iloc[0]) if held else math.nan
    out["budget_tv"] = budget
    for _, group in out[out["pareto"].astype(bool)].groupby("controller", sort=False):
        holds = group[group["test_failures"] == 0]
        ok = holds[holds["test_tv"] <= budget]
        if len(ok):
            index = ok["test_rms"].idxmin()
            out.loc[index, "within_budget"] = True
        elif math.isnan(budget) and len(holds):
            index = holds["test_rms"].idxmin()
        else:
            index = group["test_tv"].idxmin()
        out.loc[index, "chosen"] = True
    return out


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        number = float(value)
        if math.isnan(number):
            return "nan"
        if math.isinf(number):
            return "inf" if number > 0 else "-inf"
        return repr(int(value)) if isinstance(value, int) else repr(number)
    return json.dumps(str(value), ensure_ascii=False)


def write_tuned(table: pd.DataFrame, path: Path, config: TuneConfig) -> None:
    """Write the chosen points of ``table`` as ``tuned.toml`` (module docstring)."""
    lines = [
        "# Tuned controller parameters, written by `afsmc-study tune`.",
        f"# Rule: {RULE}.",
        "",
        "[tune]",
    ]
    budget = float(table["budget_tv"].iloc[0]) if len(table) else math.nan
    for key, value in (
        ("config", config.file),
        ("config_sha256", config.sha256),
        ("fingerprint", config.fingerprint),
        ("budget_controller", config.budget_controller),
        ("budget_tv", budget),
    ):
        lines.append(f"{key} = {_toml_value(value)}")
    for _, row in table[table["chosen"]].iterrows():
        params = json.loads(row["params"])
        lines += ["", f"[controllers.{_toml_value(row['controller'])}]"]
        for key in ("controller_name", "trial", "within_budget", "test_rms", "test_tv"):
            value = row[key]
            value = int(value) if key == "trial" else value
            value = bool(value) if key == "within_budget" else value
            lines.append(f"{'name' if key == 'controller_name' else key} = {_toml_value(value)}")
        inline = ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in params.items())
        lines.append(f"params = {{ {inline} }}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_tuned(path: str | Path) -> dict[str, tuple[str, dict[str, float]]]:
    """Read a ``tuned.toml``: label → (registered name, params).

    Raises
    ------
    ConfigError
        On malformed TOML, an unknown key, a missing name or a non-numeric parameter.
    FileNotFoundError
        If the file does not exist.
    """
    file = str(path)
    try:
        data = tomllib.loads(read_text_file(Path(path)))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(file, "TOML syntax", "", "valid TOML", problem=str(exc)) from None
    top = Where(file, "")
    check_table(top, data, ("tune", "controllers"), required=("controllers",))
    controllers = check_table(top.key("controllers"), data["controllers"], allowed=None)
    out = {}
    for label, table in controllers.items():
        at = top.key(f"controllers.{label}")
        entry = check_table(
            at,
            table,
            ("name", "trial", "within_budget", "test_rms", "test_tv", "params"),
            required=("name", "params"),
        )
        name = check_string(at.key("name"), entry["name"])
        params = check_table(at.key("params"), entry["params"], allowed=None)
        out[label] = (
            name,
            {key: check_number(at.key(f"params.{key}"), value) for key, value in params.items()},
        )
    return out


def apply_tuned(config: StudyConfig, path: str | Path) -> StudyConfig:
    """``config`` with the parameters of the tuned file ``path`` merged in (module docstring).

    Raises
    ------
    ConfigError
        If a tuned label is not a controller label of ``config``, its name differs, or the
        controller rejects a parameter.
    """
    tuned = read_tuned(path)
    file = str(path)
    entries = list(config.controllers)
    for label, (name, params) in tuned.items():
        at = Where(file, f"controllers.{label}")
        index = _match(at, config, label, name)
        entry = entries[index]
        if entry.name != name:
            raise at.key("name").error(
                name, f"{entry.name!r}, the name of {label!r} in {config.file}"
            )
        merged = {**entry.params, **params}
        try:
            make_controller(name, **merged)
        except (TypeError, ValueError) as exc:
            key = next((k for k in params if k in str(exc)), None)
            where = at.key(f"params.{key}") if key else at.key("params")
            raise where.error(
                params.get(key, params) if key else params,
                f"a parameter the {name!r} controller accepts ({exc})",
            ) from None
        entries[index] = dataclasses.replace(entry, label=entry.label + TUNED_SUFFIX, params=merged)
    text = (
        config.text
        + f"\n# --params {file}:\n"
        + "".join(f"# {line}\n" for line in read_text_file(Path(path)).splitlines())
    )
    return dataclasses.replace(config, controllers=tuple(entries), text=text)


def _match(at: Where, config: StudyConfig, label: str, name: str) -> int:
    labels = [entry.label for entry in config.controllers]
    if label in labels:
        return labels.index(label)
    by_name = [i for i, entry in enumerate(config.controllers) if entry.name == name]
    if len(by_name) == 1:
        return by_name[0]
    raise at.error(
        label,
        f"a controller label of {config.file} (one of {', '.join(labels)}) "
        f"or a name used by exactly one of its controllers",
        problem=f"unknown controller {label!r} ({len(by_name)} entries named {name!r})",
    )
