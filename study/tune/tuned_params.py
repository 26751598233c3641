"""``tuned.toml``: one chosen point per tuned controller, and ``afsmc-study run --params``.

:func:`write_tuned` writes, for every controller that has one, the point the validation rule
of :mod:`study.tune.choice` chose (the rule is stated in the file, as a comment and as
``[tune] rule``), with its validation and test outcomes and the spread of the per-seed
choices' test tail RMS across seeds; a controller with no point within the effort cap on
validation is listed under ``[tune] not_chosen`` and gets no entry.

``afsmc-study run CONFIG --params tuned.toml`` (:func:`apply_tuned`) merges each
``[controllers."<label>"].params`` table over the params of one controller entry of the
config: the entry with exactly that **label** (so ``afsmc`` does not touch
``afsmc-noadapt``); if no entry has that label, the only entry whose registered ``name`` is
the file's ``name`` (e.g. ``sta-smc`` → ``"sta-smc (Levant gains)"``). The entry's ``name``
must equal the file's ``name``. Every entry that receives tuned parameters is relabelled
``"<label> [tuned]"``, so no table or figure passes tuned gains off as the paper's (the
report's reference and a ``[[scenarios]]`` entry's ``controllers`` follow it); the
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
from study.config.axes import ExplicitScenario
from study.config.controllers import RESERVED_PARAMS
from study.config.study_config import StudyConfig
from study.config.validation import (
    ConfigError,
    Where,
    check_number,
    check_string,
    check_table,
    parse_toml,
    read_text_file,
)
from study.tune.choice import RULE

if TYPE_CHECKING:
    from study.tune.config import TuneConfig

__all__ = ["ENTRY_KEYS", "TUNED_SUFFIX", "apply_tuned", "read_tuned", "write_tuned"]

ENTRY_KEYS = (
    "name",
    "seed",
    "trial",
    "trials",
    "validation_rms",
    "validation_tv",
    "test_rms",
    "test_tv",
    "test_rms_over_seeds",
    "seeds_within_cap",
    "params",
)
"""The keys of a ``[controllers."<label>"]`` table of ``tuned.toml``."""


TUNED_SUFFIX = " [tuned]"
"""Appended to the label of every controller entry that receives tuned parameters."""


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


def write_tuned(summary: pd.DataFrame, path: Path, config: TuneConfig) -> None:
    """Write the chosen points of a tune run as ``tuned.toml`` (module docstring).

    Parameters
    ----------
    summary : DataFrame
        :func:`study.tune.choice.tuned_summary` of the tune table.
    path : Path
        The file to write.
    config : TuneConfig
        The tune config (named in the file, with its seeds and budget).
    """
    cap = float(summary["cap_tv"].iloc[0]) if len(summary) else math.nan
    chosen = summary[summary["status"] == "chosen"]
    lines = [
        "# Tuned controller parameters, written by `afsmc-study tune`.",
        f"# Rule: {RULE}.",
        "# test_rms_over_seeds: the test tail RMS (rad) of the per-seed choices, "
        "[min, median, max] over the seeds.",
    ]
    lines += [f"# {row['controller']}: {row['status']}" for _, row in summary.iterrows()]
    lines += ["", "[tune]"]
    not_chosen = summary[summary["status"] != "chosen"]
    for key, value in (
        ("config", config.file),
        ("config_sha256", config.sha256),
        ("fingerprint", config.fingerprint),
        ("rule", RULE),
        ("budget_controller", config.budget_controller),
        ("cap_tv", cap),
        ("trials_per_dimension", config.trials_per_dimension),
    ):
        lines.append(f"{key} = {_toml_value(value)}")
    lines.append(f"seeds = [{', '.join(str(seed) for seed in config.seeds)}]")
    inline = ", ".join(
        f"{_toml_value(row['controller'])} = {_toml_value(row['status'])}"
        for _, row in not_chosen.iterrows()
    )
    lines.append(f"not_chosen = {{ {inline} }}" if inline else "not_chosen = {}")
    lines += ["", "[controllers]"]
    trials = {c.entry.label: config.trials(c) for c in config.controllers}
    for _, row in chosen.iterrows():
        label = str(row["controller"])
        params = json.loads(row["params"])
        name = str(row["controller_name"])
        lines += ["", f"[controllers.{_toml_value(label)}]", f"name = {_toml_value(name)}"]
        for key in ("seed", "trial", "seeds_within_cap"):
            lines.append(f"{key} = {int(row[key])}")
        if label in trials:
            lines.append(f"trials = {trials[label]}")
        for key in ("validation_rms", "validation_tv", "test_rms", "test_tv"):
            lines.append(f"{key} = {_toml_value(float(row[key]))}")
        spread = ", ".join(
            _toml_value(float(row[f"test_rms_{k}"])) for k in ("min", "median", "max")
        )
        lines.append(f"test_rms_over_seeds = [{spread}]")
        inline = ", ".join(f"{json.dumps(k)} = {_toml_value(v)}" for k, v in params.items())
        lines.append(f"params = {{ {inline} }}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def read_tuned(path: str | Path) -> dict[str, tuple[str, dict[str, float]]]:
    """Read a ``tuned.toml``: label → (registered name, params).

    Parameters
    ----------
    path : str or Path
        The tuned file.

    Returns
    -------
    dict
        Each ``[controllers."<label>"]`` label → (its registered ``name``, its ``params`` as
        parameter → float).

    Raises
    ------
    ConfigError
        On malformed TOML, an unknown key, a missing name or a non-numeric parameter.
    FileNotFoundError
        If the file does not exist.
    """
    file = str(path)
    try:
        data = parse_toml(read_text_file(Path(path)), file)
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
            ENTRY_KEYS,
            required=("name", "params"),
        )
        name = check_string(at.key("name"), entry["name"])
        params = check_table(at.key("params"), entry["params"], allowed=None)
        for key in params:
            if key in RESERVED_PARAMS:  # as in a study config: not a value a file can set
                raise at.key(f"params.{key}").error(
                    params[key], f"a tuned parameter ({RESERVED_PARAMS[key]})"
                )
        out[label] = (
            name,
            {key: check_number(at.key(f"params.{key}"), value) for key, value in params.items()},
        )
    return out


def apply_tuned(config: StudyConfig, path: str | Path) -> StudyConfig:
    """``config`` with the parameters of the tuned file ``path`` merged in (module docstring).

    Parameters
    ----------
    config : StudyConfig
        The study config.
    path : str or Path
        The tuned file (``tuned.toml``).

    Returns
    -------
    StudyConfig
        ``config`` with each matched entry's params merged and ``" [tuned]"`` appended to its
        label (the report's reference and the ``controllers`` lists of the explicit
        scenarios relabelled with it), and the tuned file's text appended to the config text
        as comments.

    Raises
    ------
    ConfigError
        If a tuned label is not a controller label of ``config``, its name differs, or the
        controller rejects a parameter.
    """
    tuned = read_tuned(path)
    file = str(path)
    if not tuned:
        raise Where(file, "controllers").error(
            {},
            "at least one tuned controller (the tuning chose none: see [tune] not_chosen)",
        )
    entries = list(config.controllers)
    report = config.report
    relabelled: dict[str, str] = {}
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
        except Exception as exc:  # a factory that breaks on a value is that value's fault
            key = next((k for k in params if k in str(exc)), None)
            where = at.key(f"params.{key}") if key else at.key("params")
            raise where.error(
                params.get(key, params) if key else params,
                f"a parameter the {name!r} controller accepts ({exc})",
            ) from None
        entries[index] = dataclasses.replace(entry, label=entry.label + TUNED_SUFFIX, params=merged)
        relabelled[entry.label] = entry.label + TUNED_SUFFIX
        if report.reference == entry.label:  # the report's reference follows its relabelling
            report = dataclasses.replace(report, reference=entry.label + TUNED_SUFFIX)
    text = (
        config.text
        + f"\n# --params {file}:\n"
        + "".join(f"# {line}\n" for line in read_text_file(Path(path)).splitlines())
    )
    return dataclasses.replace(
        config,
        controllers=tuple(entries),
        scenarios=_relabel_scenarios(config.scenarios, relabelled),
        text=text,
        report=report,
    )


def _relabel_scenarios(
    scenarios: tuple[ExplicitScenario, ...], relabelled: dict[str, str]
) -> tuple[ExplicitScenario, ...]:
    """``scenarios`` with each ``controllers`` list naming the tuned labels, so a scenario
    restricted to a tuned controller keeps its runs."""
    return tuple(
        scenario
        if scenario.controllers is None
        else dataclasses.replace(
            scenario,
            controllers=tuple(relabelled.get(label, label) for label in scenario.controllers),
        )
        for scenario in scenarios
    )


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
