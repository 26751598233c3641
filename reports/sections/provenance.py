"""Provenance, model and deviations: where the numbers come from and what was simulated.

Everything here is read from the manifests (config text, code and package versions, seeds,
date, machine; the simulation settings and each controller's parameters as they ran, through
:mod:`reports.data.manifest`), from :data:`afsmc.plant.NOMINAL`, and from
:data:`afsmc.deviations.DEVIATIONS` when it exists.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from reports.data.manifest import StudyRecord
from reports.data.result_set import ResultSet
from reports.render.numbers import format_value
from reports.render.reference_text import reference_text
from reports.render.tables import Table, format_number

__all__ = [
    "controller_table",
    "deviation_table",
    "folders_table",
    "manifest_json",
    "manifest_table",
    "package_differences",
    "plant_table",
    "simulation_table",
]

_LONG = ("config_text", "packages", "platform", "controllers")
_SCALARS = (
    "study",
    "description",
    "config_file",
    "config_sha256",
    "code_version",
    "python",
    "date",
    "n_runs",
    "n_failed",
    "n_errors",
    "complete",
    "n_computed",
    "n_skipped",
    "wall_time",
    "jobs",
    "scheduler",
)


def _text(value: Any) -> str:
    """A manifest value or parameter: numbers to 3 significant digits, in lists too."""
    return format_value(value)


def folders_table(sets: Mapping[str, ResultSet]) -> Table:
    """One row per results folder: study, config sha256, code version, date, runs, failures.

    Parameters
    ----------
    sets : mapping of str to ResultSet
        Role (e.g. ``"main"``) → the results folder, in row order.

    Returns
    -------
    Table
        Anchor ``table-folders``: per folder its role, path, the manifest's study, the first
        16 characters of its config's SHA-256, code version and date ("–" when the manifest
        lacks one), and its runs / failed runs.
    """
    rows = []
    for role, result in sets.items():
        m = result.manifest
        n = len(result.metrics)
        failed = int((~result.metrics["success"]).sum()) if "success" in result.metrics else 0
        rows.append(
            [
                role,
                str(result.path),
                str(m.get("study", "–")),
                str(m.get("config_sha256", "–"))[:16],
                str(m.get("code_version", "–")),
                str(m.get("date", "–")),
                f"{n} / {failed}",
            ]
        )
    return Table(
        "table-folders",
        "Results folders",
        [
            "role",
            "folder",
            "study",
            "config sha256 (first 16)",
            "code version",
            "date",
            "runs / failed",
        ],
        rows,
    )


def manifest_table(manifest: Mapping[str, Any], role: str) -> Table:
    """The manifest's entries as one table (packages and platform on one row each).

    The config text and the controllers are left out (printed elsewhere).

    Parameters
    ----------
    manifest : mapping
        A results folder's manifest.
    role : str
        The folder's role (e.g. ``"main"``): the table's anchor is ``table-manifest-<role>``.

    Returns
    -------
    Table
        One row per entry: the known scalar entries first, the others after, then
        ``packages`` and ``platform``.
    """
    rows = [[key, _text(manifest[key])] for key in _SCALARS if key in manifest]
    rows += [
        [key, _text(value)]
        for key, value in manifest.items()
        if key not in _SCALARS and key not in _LONG
    ]
    for key in ("packages", "platform"):
        value = manifest.get(key)
        if isinstance(value, Mapping):
            rows.append([key, ", ".join(f"{k} {v}" for k, v in value.items())])
    return Table(
        f"table-manifest-{role}",
        f"Manifest of the {role} results",
        ["entry", "value"],
        rows,
        note="The full manifests and configs are printed in the appendix.",
    )


def _version_text(version: Any) -> str:
    return "absent" if version is None else str(version)


def package_differences(sets: Mapping[str, ResultSet]) -> list[str]:
    """Sentences saying whether each folder's package and code versions match the main one's.

    Parameters
    ----------
    sets : mapping of str to ResultSet
        Role → the results folder; it must hold the role ``"main"``.

    Returns
    -------
    list of str
        One sentence per folder other than the main one: that it matches, or the code version
        and each package whose version differs (main → that folder's), a package recorded on
        one side only among them (``absent`` on the other).

    Raises
    ------
    ValueError
        If ``sets`` has no ``"main"`` folder (the one every other is compared with).
    """
    if "main" not in sets:
        raise ValueError(
            f"package_differences: no 'main' results folder among the roles "
            f"{sorted(sets)}; expected the main study's folder under the role 'main' (every "
            "other folder is compared with it)"
        )
    main = sets["main"].manifest
    ours = main.get("packages") or {}
    sentences = []
    for role, result in sets.items():
        if role == "main":
            continue
        other = result.manifest
        theirs = other.get("packages") or {}
        differ = [
            f"{k} {_version_text(ours.get(k))} → {_version_text(theirs.get(k))}"
            for k in dict.fromkeys([*ours, *theirs])
            if ours.get(k) != theirs.get(k)
        ]
        if other.get("code_version") != main.get("code_version"):
            differ.insert(0, f"code {main.get('code_version')} → {other.get('code_version')}")
        sentences.append(
            f"The {role} results were produced with the same code and package "
            "versions as the main results."
            if not differ
            else f"The {role} results differ from the main ones in: {'; '.join(differ)}."
        )
    return sentences


def manifest_json(manifest: Mapping[str, Any]) -> str:
    """The manifest as JSON, one top-level entry per line (nested values kept compact).

    The config text is replaced by a pointer to where it is printed.

    Parameters
    ----------
    manifest : mapping
        A results folder's manifest (values that are not JSON are written with ``str``).

    Returns
    -------
    str
        The JSON text.
    """
    shown = dict(manifest)
    if "config_text" in shown:
        shown["config_text"] = "(printed as the config)"
    lines = [
        f"  {json.dumps(key, ensure_ascii=False)}: "
        f"{json.dumps(value, default=str, ensure_ascii=False)}"
        for key, value in shown.items()
    ]
    return "{\n" + ",\n".join(lines) + "\n}"


def plant_table(plants: Sequence[str] = ("paper",)) -> Table:
    """The nominal parameters of every plant of the study (each a registered plant).

    Parameters
    ----------
    plants : sequence of str, optional
        Names of registered plants (default ``("paper",)``).

    Returns
    -------
    Table
        Anchor ``table-plant``: one row per plant and parameter (symbol, meaning, value,
        unit), each plant's description in the note.
    """
    from afsmc.plants.registry import get_plant

    rows = []
    described = []
    for name in plants:
        plant = get_plant(name)
        described.append(f"{name}: {plant.description}")
        for key, value in plant.parameters.items():
            meaning, unit = plant.parameter_docs.get(key, ("", ""))
            rows.append([name, key, meaning, format_number(value), unit])
    return Table(
        "table-plant",
        "Nominal plant" + ("s" if len(plants) > 1 else ""),
        ["plant", "symbol", "meaning", "value", "unit"],
        rows,
        note="; ".join(described) + ". Mismatch scenarios multiply these parameters by name; "
        "the controllers keep their nominal model.",
    )


def simulation_table(record: StudyRecord) -> Table:
    """Simulation settings and reference as the manifest records them (what ran).

    Parameters
    ----------
    record : StudyRecord
        The study's record (its ``simulation`` entry).

    Returns
    -------
    Table
        Anchor ``table-simulation``: duration, sample period, integration, metric tail, and
        the reference of each angle (per plant when each plant runs its own).
    """
    sim = record.simulation
    reference = sim["reference"]
    tail = sim.get("tail_start")
    rows = [
        ["duration T", f"{format_number(sim['T'])} s"],
        ["controller sample period Ts", f"{format_number(sim['Ts'])} s (zero-order hold)"],
        ["plant integration", f"classical RK4, {sim['substeps']} step(s) per sample"],
        ["metric tail", "t ≥ T/2" if tail is None else f"t ≥ {format_number(tail)} s"],
    ]
    references = sim.get("plant_references", {}) if reference == "plant" else {"": reference}
    for plant, ref in references.items():
        where = f" ({plant})" if plant else ""
        for i in (0, 1):  # a number per angle (a sinusoid) or a list per angle (a multisine)
            a, w, phi = (ref[k][i] for k in ("amplitude", "omega", "phase"))
            text = reference_text(i + 1, a, w, phi, float(ref["offset"][i]))
            rows.append([f"reference q_d{i + 1}{where}", text])
    return Table("table-simulation", "Simulation and reference", ["setting", "value"], rows)


def controller_table(record: StudyRecord) -> Table:
    """Each controller of the study: label, registered name, overrides, parameters that ran.

    Parameters
    ----------
    record : StudyRecord
        The study's record (its controllers).

    Returns
    -------
    Table
        Anchor ``table-controllers``: one row per controller, its overrides as JSON
        ("defaults" when none) and every parameter as it ran ("(no run)" when not recorded).
    """
    rows = []
    for entry in record.controllers:
        if entry.parameters is None:
            resolved = "(no run)"
        else:
            resolved = "; ".join(
                f"{k} = {_text(v)}" for k, v in entry.parameters.items() if k != "name"
            )
        # the overrides as the config gives them (JSON), the parameters as they ran
        overrides = (
            json.dumps(entry.overrides, default=str, ensure_ascii=False)
            if entry.overrides
            else "defaults"
        )
        rows.append([entry.label, entry.name, overrides, resolved])
    return Table(
        "table-controllers",
        "Controllers and their parameters",
        ["label", "registered name", "overrides", "all parameters (as run)"],
        rows,
        note="The parameters each controller was built with for its runs, as the manifest "
        "records them."
        if rows
        else "The manifest lists no controllers.",
    )


def deviation_table() -> Table | None:
    """The deviations from the paper, from :data:`afsmc.deviations.DEVIATIONS` (None if absent).

    Returns
    -------
    Table or None
        Anchor ``table-deviations``: item, paper, here and reason of each deviation; None
        when :mod:`afsmc.deviations` cannot be imported.
    """
    try:
        from afsmc.deviations import DEVIATIONS
    except ImportError:
        return None
    rows = [
        [
            str(d.get("item", "")),
            str(d.get("paper", "")),
            str(d.get("here", "")),
            str(d.get("reason", "")),
        ]
        for d in DEVIATIONS
    ]
    return Table(
        "table-deviations", "Deviations from the paper", ["item", "paper", "here", "reason"], rows
    )
