"""What the manifest records of a study beyond provenance: what ran, and where it is stored.

Reports read these entries instead of rebuilding controllers with today's code or guessing
the scenario axes from column names (a report built after a change of defaults must show the
parameters that ran):

``controllers[i].parameters``
    The controller as it was built for the runs (its :meth:`~afsmc.controller.Controller.describe`,
    made JSON-safe by :func:`json_safe`: floats exact, arrays as lists), ``packed`` (the header
    of its packed vector by field name, :class:`~afsmc.layout.ParameterLayout`) and
    ``parameters_sha256``, the SHA-256 of its packed vector that the fingerprint records.
``axes``
    Each scenario axis → the columns of ``metrics.parquet`` holding it and its values
    (:func:`axis_map`).
``simulation``
    The resolved ``[simulation]`` settings (duration, sample period, sub-steps, reference,
    metric tail).
``report``
    The resolved ``[report]`` table (:mod:`study.config.report`: title, reference controller,
    equivalence margin, within-cell axes), :func:`report_record`.
``companions``
    Only in a study run with companions (the main job): role → the companion's results
    folder, relative to this one (``{"roa": "../roa", ...}``), :func:`companion_links`.

:data:`MANIFEST_FORMAT` is the version of this layout; :mod:`reports.data.manifest` refuses a
folder whose manifest is older.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from afsmc.plants.registry import get_plant, plant_origin
from study.config.axes import DEFAULT_PLANT, Axes
from study.config.study_config import StudyConfig
from study.design.scenarios import AXIS_COLUMNS, RunSpec, factor_names
from study.sim.simulator import plant_reference

__all__ = [
    "MANIFEST_FORMAT",
    "axis_map",
    "companion_links",
    "controller_records",
    "json_safe",
    "report_record",
    "simulation_record",
    "study_plants",
]

MANIFEST_FORMAT = 3
"""Version of the manifest's layout: 2 added ``controllers[].parameters``, ``axes`` and
``simulation`` (format 1, unnumbered, had none of them); 3 added ``report`` and
``companions``."""


def json_safe(value: Any) -> Any:
    """``value`` as plain JSON types: arrays and tuples as lists, NumPy scalars as Python ones.

    Floats stay floats (JSON writes their ``repr``, which reads back to the same double);
    non-finite floats are written as ``NaN`` / ``Infinity``, which :mod:`json` reads back.
    Anything else that JSON cannot hold becomes its ``str``.

    Parameters
    ----------
    value : object
        A controller description, a dataclass, a mapping, a sequence or a scalar.

    Returns
    -------
    object
        The same structure made of dict, list, str, int, float, bool and None.
    """
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        return json_safe(value.item())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return json_safe(dataclasses.asdict(value))
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def controller_records(
    config: StudyConfig,
    specs: Sequence[RunSpec],
    parts: Mapping[str, tuple[dict[str, Any], str]],
    origin: Mapping[str, Mapping[str, str]],
) -> list[dict[str, Any]]:
    """One entry per controller of ``config``: label, name, overrides and resolved parameters.

    Parameters
    ----------
    config : StudyConfig
        The study.
    specs : sequence of RunSpec
        Its runs.
    parts : mapping
        Run id → (fingerprint parts, fingerprint), as the runner computed them.
    origin : mapping
        Registered name → the distribution and version providing it (may be empty).

    Returns
    -------
    list of dict
        ``label``, ``name``, ``params`` (the config's overrides), ``family`` and ``swept``
        (the config entry it came from and the parameters that entry sweeps), the origin,
        ``parameters`` (the description of the controller as built for its runs),
        ``packed`` (the header of its packed vector by field name, the values its kernel
        read; None without a declared layout), ``parameters_sha256`` and ``information``
        (what it declares it is given, :mod:`afsmc.information`; None when it declares
        nothing) (all None for a controller without runs).
    """
    built: dict[str, dict[str, Any]] = {}
    for spec in specs:
        found = parts.get(spec.run_id)
        if found and spec.controller.label not in built:
            built[spec.controller.label] = found[0]["controller"]
    records = []
    for c in config.controllers:
        record: dict[str, Any] = {
            "label": c.label,
            "name": c.name,
            "params": json_safe(c.params),
            "family": c.family or c.label,
            "swept": list(c.swept),
            **origin.get(c.name, {}),
        }
        part = built.get(c.label, {})
        record["parameters"] = part.get("describe")
        record["packed"] = part.get("packed")
        record["parameters_sha256"] = part.get("parameters_sha256")
        record["information"] = part.get("information")
        records.append(record)
    return records


def _values(axes: Axes | None, config: StudyConfig, name: str) -> tuple[list[Any], list[Any]]:
    """(values of the [axes] entry or [], values over every scenario), deduplicated in order."""
    factors = factor_names(config)

    def plain(value: Any) -> Any:
        if name == "disturbance":
            return value.label
        if name == "mass":
            other = dict(value.other)
            return [value.m0, value.m1, value.l, *(other.get(k, 1.0) for k in factors)]
        if name == "measurement_noise":
            return [value.q, value.qdot, value.seed]
        if name in ("friction", "actuator", "sensor"):
            return json_safe(list(value.columns().values()))
        return json_safe(value)

    declared = [plain(v) for v in getattr(axes, name)] if axes is not None else []
    explicit = [plain(getattr(s, name)) for s in config.scenarios]
    every: list[Any] = []
    for value in declared + explicit:
        if value not in every:
            every.append(value)
    return declared, every


def axis_map(config: StudyConfig) -> dict[str, dict[str, Any]]:
    """Each scenario axis → the table columns holding it, the declared and the stored values.

    Parameters
    ----------
    config : StudyConfig
        The study.

    Returns
    -------
    dict
        For each axis of :data:`~study.design.scenarios.AXIS_COLUMNS` (``plant``, ``disturbance``,
        ``mass``, ``initial_angles``, ``measurement_noise``, ``u_max``, ``track_limit``,
        ``friction``, ``actuator``, ``sensor``, ``Ts``) and ``scenario`` (the factorial
        matrix ``"axes"`` and each explicit ``[[scenarios]]`` label): ``columns`` (the columns
        of ``metrics.parquet``, one per component of a value), ``axis`` (the values listed
        under ``[axes]``, empty if the study has no ``[axes]``) and ``values`` (every value a
        run of the study has, the explicit scenarios' included). A value of a multi-column
        axis is a list in column order (``friction``: its label, b1, b2, c1, c2, w, b_c, c_c;
        ``actuator``: its label, bandwidth, rate limit; ``sensor``: its label, delay, counts,
        rate estimate, cut-off); ``disturbance`` values are the disturbance labels.
    """
    out: dict[str, dict[str, Any]] = {}
    for name, columns in AXIS_COLUMNS.items():
        declared, every = _values(config.axes, config, name)
        if name == "mass":
            columns = (*columns, *(f"{key}_factor" for key in factor_names(config)))
        out[name] = {"columns": list(columns), "axis": declared, "values": every}
    groups = (["axes"] if config.axes is not None else []) + [s.label for s in config.scenarios]
    out["scenario"] = {"columns": ["scenario"], "axis": [], "values": groups}
    return out


def simulation_record(config: StudyConfig) -> dict[str, Any]:
    """The resolved ``[simulation]`` table: T, Ts, substeps, tail_start and the reference.

    Parameters
    ----------
    config : StudyConfig
        The study's validated config.

    Returns
    -------
    dict
        The ``[simulation]`` settings as plain values, with ``plants`` (:func:`study_plants`)
        and ``plant_origins`` (plant → its ``distribution`` and ``version``); without a
        reference of its own, ``reference`` is ``"plant"`` and ``plant_references`` holds each
        plant's default reference.
    """
    record = json_safe(config.simulation)
    assert isinstance(record, dict)
    if config.simulation.reference is None:  # each plant's own: record what ran
        record["reference"] = "plant"
        record["plant_references"] = {
            name: json_safe(plant_reference(get_plant(name))) for name in study_plants(config)
        }
    record["plants"] = list(study_plants(config))
    record["plant_origins"] = {name: _plant_origin(name) for name in study_plants(config)}
    return record


def _plant_origin(name: str) -> dict[str, str]:
    """The distribution and version that provide plant ``name`` (a plugin's, or this one's)."""
    distribution, version = plant_origin(name)
    return {"distribution": distribution, "version": version}


def study_plants(config: StudyConfig) -> tuple[str, ...]:
    """The plants a study runs on, in axis order (then the explicit scenarios').

    Parameters
    ----------
    config : StudyConfig
        The study's validated config.

    Returns
    -------
    tuple of str
        The plant names, each once, in order of first appearance; the default plant alone
        when the config names none.
    """
    names = list(config.axes.plant) if config.axes is not None else []
    names += [s.plant for s in config.scenarios]
    return tuple(dict.fromkeys(names)) or (DEFAULT_PLANT,)


def report_record(config: StudyConfig) -> dict[str, Any]:
    """The resolved ``[report]`` table: title, reference, equivalence and within_cell.

    Parameters
    ----------
    config : StudyConfig
        The study's validated config.

    Returns
    -------
    dict
        The ``[report]`` settings as plain (JSON) values.
    """
    record = json_safe(config.report)
    assert isinstance(record, dict)
    return record


def companion_links(out: str | Path, companions: Mapping[str, str | Path]) -> dict[str, str]:
    """Each companion's results folder as a path relative to the study's folder ``out``.

    Parameters
    ----------
    out : str or Path
        The study's results folder.
    companions : mapping
        Role (``roa``, ``ablation``, ...) → the companion's results folder.

    Returns
    -------
    dict
        Role → the folder relative to ``out`` in POSIX form (``"../roa"``), as the manifest's
        ``companions`` records it.
    """
    base = os.path.abspath(out)
    return {
        str(role): Path(os.path.relpath(os.path.abspath(folder), base)).as_posix()
        for role, folder in companions.items()
    }
