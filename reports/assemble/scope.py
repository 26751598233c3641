"""What a report covers: the companion folders it reads and the sections that apply.

A study's report reads the study's own results folder and the companion folders named either
explicitly (``afsmc-study report DIR --roa DIR2 ...``) or by the study's manifest
(``companions``, which the main job writes: role → folder relative to the study's,
:func:`study.store.manifest_record.companion_links`). A folder beside the study's that neither names
is not read: a study written into ``results/mystudy`` next to the main job's ``results/roa``
reports only its own results.

A section that does not apply to the study (no region-of-attraction companion, no
super-twisting controller, no stored nominal time series, ...) is left out of the report, not
rendered as a stub; :func:`about_section` says, near the top, which companions were used and
which sections were left out and why.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from reports.data.manifest import StudyRecord
from reports.data.result_set import ResultSet
from reports.render.html import Paragraph, Section

__all__ = [
    "COMPANION_ROLES",
    "Companion",
    "Omission",
    "about_section",
    "adaptation_pair",
    "companion_folders",
    "runs_controller",
]

COMPANION_ROLES = (
    "roa",
    "ablation",
    "montecarlo",
    "realism",
    "frontier",
    "learning",
    "learning-paper",
    "arm",
    "arm-frontier",
    "tune",
)
"""The companion folders a report can read, by role."""

_WHAT = {
    "roa": "region of attraction",
    "ablation": "ablation",
    "montecarlo": "Monte Carlo",
    "realism": "realism",
    "frontier": "frontier",
    "learning": "learning (exciting reference)",
    "learning-paper": "learning (the paper's reference)",
    "arm": "the second plant, the two-link arm",
    "arm-frontier": "the arm's robustness–effort frontiers",
    "tune": "tuning",
}


@dataclass(frozen=True)
class Companion:
    """A companion folder the report was told about.

    Attributes
    ----------
    role : str
        One of :data:`COMPANION_ROLES`.
    folder : Path
        The folder (a manifest link resolved against the study's folder).
    source : str
        ``"argument"`` (given on the command line) or ``"manifest"`` (linked by the study).
    """

    role: str
    folder: Path
    source: str


@dataclass(frozen=True)
class Omission:
    """A section left out of the report: its anchor, its title and why.

    Attributes
    ----------
    key : str
        The section's anchor (its key in the report's titles).
    title : str
        The section's title.
    reason : str
        Why it was left out (e.g. ``"no arm study (--arm DIR)"``), shown in parentheses
        after the title by :func:`about_section`.
    """

    key: str
    title: str
    reason: str


def companion_folders(
    main: ResultSet, given: Mapping[str, str | Path | None]
) -> dict[str, Companion]:
    """The companion folders of the report of ``main``: the arguments, else the links.

    Parameters
    ----------
    main : ResultSet
        The study's results folder.
    given : mapping
        Role → folder given explicitly (None: not given).

    Returns
    -------
    dict
        Role → :class:`Companion`, for the roles given or linked (in
        :data:`COMPANION_ROLES` order); a sibling folder neither names is not listed.
    """
    links = main.record.companions
    out: dict[str, Companion] = {}
    for role in COMPANION_ROLES:
        explicit = given.get(role)
        if explicit is not None:
            out[role] = Companion(role, Path(explicit), "argument")
        elif role in links:
            out[role] = Companion(role, Path(os.path.normpath(main.path / links[role])), "manifest")
    return out


def runs_controller(record: StudyRecord, name: str) -> bool:
    """Whether the study runs a controller registered as ``name`` (e.g. ``afsmc``).

    Parameters
    ----------
    record : StudyRecord
        The study, as its manifest records it.
    name : str
        A registered controller name (not a label).

    Returns
    -------
    bool
        True when one of the study's controllers is registered as ``name``.
    """
    return any(c.name == name for c in record.controllers)


def _scale(parameters: Mapping[str, object]) -> float | None:
    value = parameters.get("adaptation_scale")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value)


def adaptation_pair(record: StudyRecord) -> tuple[str, str] | None:
    """(adaptive, ablated): two ``afsmc`` controllers alike but for adaptation being off.

    The adaptive one is the report's reference when it is such a controller, else the first
    ``afsmc`` controller with an ablated twin (the same parameters, ``adaptation_scale = 0``).

    Parameters
    ----------
    record : StudyRecord
        The study.

    Returns
    -------
    tuple of str or None
        The two labels, or None when the study has no such pair.
    """
    afsmc = [c for c in record.controllers if c.name == "afsmc" and c.parameters]
    rest = {
        c.label: {
            k: v for k, v in (c.parameters or {}).items() if k not in ("adaptation_scale", "name")
        }
        for c in afsmc
    }
    off = [c.label for c in afsmc if _scale(c.parameters or {}) == 0.0]
    on = [c.label for c in afsmc if (_scale(c.parameters or {}) or 0.0) != 0.0]
    reference = record.report.reference
    on.sort(key=lambda label: label != reference)  # the reference first, then config order
    for adaptive in on:
        for ablated in off:
            if rest[adaptive] == rest[ablated]:
                return adaptive, ablated
    return None


def about_section(
    main: ResultSet,
    used: Mapping[str, Path],
    companions: Mapping[str, Companion],
    omitted: Sequence[Omission],
    html_only: Sequence[tuple[int, str]],
) -> Section:
    """The section "About this report" (anchor ``about``).

    Parameters
    ----------
    main : ResultSet
        The study.
    used : mapping
        Role → folder of each companion the report read.
    companions : mapping
        Role → :class:`Companion` given or linked (one that was not read is named as such).
    omitted : sequence of Omission
        The sections left out and why.
    html_only : sequence of (int, str)
        Number and title of the sections printed only in report.html.

    Returns
    -------
    Section
    """
    record = main.record
    report = record.report
    study = record.study or main.path.name
    section = Section("about", "About this report")
    section.add(
        Paragraph(
            f"Study '{study}' ({main.path}): {len(main.metrics)} runs of "
            f"{len(record.controllers)} controllers; the paired comparisons are made against "
            f"{report.reference} (the [report] reference), two controllers within "
            f"±{100 * report.equivalence:g} % tie."
        )
    )
    if used:
        listed = "; ".join(
            f"{_WHAT[role]} {folder} ({_how(companions[role])})" for role, folder in used.items()
        )
        section.add(Paragraph(f"Companion results used: {listed}."))
    else:
        section.add(Paragraph("Companion results used: none; the report reads this study only."))
    unread = [c for role, c in companions.items() if role not in used]
    if unread:
        section.add(
            Paragraph(
                "Linked but not read (no results there): "
                + "; ".join(f"{_WHAT[c.role]} {c.folder}" for c in unread)
                + "."
            )
        )
    if omitted:
        section.add(
            Paragraph(
                "Sections left out, as they do not apply to this study: "
                + "; ".join(f"{o.title} ({o.reason})" for o in omitted)
                + "."
            )
        )
    if html_only:
        names = ", ".join(f"{n}. {title}" for n, title in html_only)
        files = f"{main.path / 'manifest.json'}, {main.path / 'config.toml'}"
        section.add(
            Paragraph(
                f"Reference material is in report.html only (collapsed sections {names}) and in "
                f"each results folder's manifest.json and config.toml ({files}): the folders, "
                "code and package versions, hashes, configs and manifests, and every failed run."
            )
        )
    return section


def _how(companion: Companion) -> str:
    return "given as an argument" if companion.source == "argument" else "linked by the manifest"
