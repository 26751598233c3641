"""The one reader of what a results folder's manifest says ran: controllers, axes, settings.

The study engine records, in ``manifest.json`` (:mod:`study.store.manifest_record`), each
controller's parameters as built for its runs, each scenario axis with the table columns that
hold it, and the resolved simulation settings. The report reads them here and nowhere else: it
never rebuilds a controller with today's code (whose defaults may have changed since the runs)
nor guesses an axis from a column's name.

It also reads how the study asked to be reported (``report``: title, reference controller,
equivalence margin, within-cell axes; a manifest from before ``[report]`` existed gets the
defaults, :func:`study.config.report.default_report`, reference = the first controller) and
the companion folders it links (``companions``: role → folder relative to the study's).

A folder written before the manifest held the controllers, axes and simulation is refused with
:class:`OlderResultsError`, naming the folder and what is missing; there is no fallback,
because the only one possible (rebuilding from the config with today's code) is the error
this module exists to prevent. Running the study again into the folder rewrites it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from study.config.report import ReportConfig, default_report
from study.errors import UsageError

__all__ = [
    "AxisRecord",
    "ControllerRecord",
    "OlderResultsError",
    "StudyRecord",
    "read_record",
]


class OlderResultsError(UsageError):
    """A results folder whose manifest predates the entries the report reads."""


@dataclass(frozen=True)
class ControllerRecord:
    """One controller of a study, as it ran.

    Attributes
    ----------
    label : str
        Label in the study.
    name : str
        Registered name.
    overrides : dict
        The config's parameter overrides.
    parameters : dict or None
        The controller's description as built for its runs (None: the controller had no run).
    parameters_sha256 : str
        SHA-256 of its packed parameter vector (as in the runs' fingerprints).
    packed : dict or None
        The header of the packed vector by field name, the values its kernel read (None
        without a declared layout).
    family : str
        The config entry it came from (a swept entry's label template); its label when the
        manifest predates families.
    swept : tuple of str
        The parameters that entry sweeps (empty without a sweep).
    information : dict or None
        What the controller declared it is given (:mod:`afsmc.information`), None when it
        declared nothing or the manifest predates the declaration.
    """

    label: str
    name: str
    overrides: dict[str, Any]
    parameters: dict[str, Any] | None
    parameters_sha256: str = ""
    packed: dict[str, Any] | None = None
    family: str = ""
    swept: tuple[str, ...] = ()
    information: dict[str, str] | None = None


@dataclass(frozen=True)
class AxisRecord:
    """One scenario axis: the table columns holding it and its values.

    Attributes
    ----------
    name : str
        The axis (``disturbance``, ``mass``, ``initial_angles``, ``measurement_noise``,
        ``u_max``, ``Ts``, ``plant``, ``track_limit``, ``friction``, ``actuator``, ``sensor``,
        ``scenario``).
    columns : tuple of str
        Columns of the metrics table, one per component of a value.
    axis : list
        Values listed under the config's ``[axes]``.
    values : list
        Every value a run of the study has (explicit scenarios included).
    """

    name: str
    columns: tuple[str, ...]
    axis: list[Any]
    values: list[Any]


@dataclass(frozen=True)
class StudyRecord:
    """What ran, as the manifest records it.

    Attributes
    ----------
    controllers : tuple of ControllerRecord
        The controllers, in config order.
    axes : dict
        Axis name → :class:`AxisRecord`.
    simulation : dict
        The resolved ``[simulation]`` settings.
    stored_report : ReportConfig or None
        The ``[report]`` table as the manifest records it (None: the manifest predates it;
        :attr:`report` gives the defaults then).
    companions : dict
        Role → companion results folder, relative to the study's folder (empty: none linked).
    study : str
        The study's name (empty when the manifest names none).
    """

    controllers: tuple[ControllerRecord, ...]
    axes: dict[str, AxisRecord]
    simulation: dict[str, Any]
    stored_report: ReportConfig | None = None
    companions: dict[str, str] = field(default_factory=dict)
    study: str = ""

    @property
    def report(self) -> ReportConfig:
        """How the study is reported: the manifest's ``report``, or the defaults."""
        if self.stored_report is not None:
            return self.stored_report
        return default_report(self.study, [c.label for c in self.controllers])

    def parameters(self, label: str) -> dict[str, Any]:
        """The parameters controller ``label`` ran with (empty if unknown or without runs)."""
        for record in self.controllers:
            if record.label == label:
                return dict(record.parameters or {})
        return {}


def _older(folder: Path | str, missing: list[str]) -> OlderResultsError:
    return OlderResultsError(
        f"{folder}: manifest.json lacks {', '.join(missing)} (written by an older "
        "afsmc-study), expected the parameters that ran and the axis map: run the study "
        "into this folder again to rewrite it"
    )


def read_record(manifest: Mapping[str, Any], folder: Path | str) -> StudyRecord:
    """Read the controllers, axes and simulation settings of a results folder's manifest.

    Parameters
    ----------
    manifest : mapping
        The parsed ``manifest.json``.
    folder : Path or str
        The results folder (named in the error).

    Returns
    -------
    StudyRecord

    Raises
    ------
    OlderResultsError
        If the manifest lacks ``axes``, ``simulation`` or a controller's ``parameters``.
    """
    missing = []
    controllers = manifest.get("controllers")
    if not isinstance(controllers, list):
        missing.append("'controllers'")
        controllers = []
    without = [str(c.get("label")) for c in controllers if "parameters" not in c]
    if without:
        missing.append(f"the resolved parameters of {', '.join(map(repr, without))}")
    for key in ("axes", "simulation"):
        if not isinstance(manifest.get(key), Mapping):
            missing.append(repr(key))
    if missing:
        raise _older(folder, missing)
    records = tuple(
        ControllerRecord(
            label=str(c["label"]),
            name=str(c["name"]),
            overrides=dict(c.get("params") or {}),
            parameters=c.get("parameters"),
            parameters_sha256=str(c.get("parameters_sha256") or ""),
            packed=c.get("packed"),
            family=str(c.get("family") or c["label"]),
            swept=tuple(str(k) for k in c.get("swept") or ()),
            information=c.get("information"),
        )
        for c in controllers
    )
    axes = {
        str(name): AxisRecord(
            str(name), tuple(entry["columns"]), list(entry["axis"]), list(entry["values"])
        )
        for name, entry in manifest["axes"].items()
    }
    links = manifest.get("companions")
    companions = (
        {str(role): str(path) for role, path in links.items()} if isinstance(links, Mapping) else {}
    )
    return StudyRecord(
        records,
        axes,
        dict(manifest["simulation"]),
        stored_report=_report(manifest.get("report")),
        companions=companions,
        study=str(manifest.get("study") or ""),
    )


def _report(entry: Any) -> ReportConfig | None:
    """The manifest's ``report`` entry (None when absent, from an older version)."""
    if not isinstance(entry, Mapping):
        return None
    return ReportConfig(
        title=str(entry["title"]),
        reference=str(entry["reference"]),
        equivalence=float(entry["equivalence"]),
        within_cell=tuple(str(name) for name in entry.get("within_cell") or ()),
    )
