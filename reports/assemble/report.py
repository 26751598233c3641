"""``afsmc-study report DIR [--roa DIR] [--ablation DIR] [--montecarlo DIR] [--realism DIR]
[--frontier DIR] [--tune DIR]``.

:func:`build_report` reads the main results folder and the companion folders (region of
attraction, ablation, Monte Carlo, realism, frontier, tuning) named by the arguments or linked
by the study's manifest (the main job links its own, :mod:`reports.assemble.scope`); a folder
beside the study's that neither names is not read. It builds the sections that apply to the
study — one that does not (no region-of-attraction companion, no super-twisting controller,
no stored nominal series, ...) is left out, and the first section, "About this report", says
which companions were used and which sections were left out and why — renders one HTML
document (report.html) and lays the same document out as a PDF (report.pdf); provenance and
the appendix are in the HTML only; ``report-timing.json`` records what each stage and section of
the build cost (:mod:`reports.assemble.timing`). The title, the reference controller of the paired
comparisons, the equivalence margin and the within-cell axes come from the study's
``[report]`` table (:mod:`study.config.report`). The command is :mod:`afsmc_study.report`, and
``afsmc-study run`` (:mod:`afsmc_study.run`) builds the report after a study.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
from collections.abc import Callable, Mapping
from pathlib import Path

import pandas as pd

from afsmc.plants.registry import get_plant
from reports.assemble.parallel import build_timed_sections, longest_first, report_jobs
from reports.assemble.scope import (
    Companion,
    Omission,
    about_section,
    adaptation_pair,
    companion_folders,
    runs_controller,
)
from reports.assemble.timing import (
    TIMING_FILE,
    ReportTiming,
    SectionTime,
    StageClock,
    expected_costs,
    read_timing,
    slowest_text,
)
from reports.data.input_units import input_unit
from reports.data.result_set import ResultSet, load_result_set, nominal_run_ids, scenario_axes
from reports.render.html import Paragraph, Preformatted, Section, render_html
from reports.render.pdf import write_pdf
from reports.render.tables import comparison_tables
from reports.sections import (
    adaptation,
    chattering,
    failures,
    frontier,
    gain_alignment,
    hardware,
    montecarlo,
    pareto,
    provenance,
    realism,
)
from reports.sections.ablation_pairs import gain_effects
from reports.sections.arm_section import arm_section
from reports.sections.heatmaps import mass_angle_heatmaps
from reports.sections.information import information_table
from reports.sections.learning_section import learning_section
from reports.sections.roa import roa_figure, roa_table
from reports.sections.super_twisting import super_twisting_blocks
from reports.sections.tracking import paper_figures
from reports.sections.verdict import verdict_section
from study.sim.result import FAILURE_CAUSES, FailureCause
from study.store.folder import write_bytes_atomic
from study.store.reading import require_complete

__all__ = ["SECTION_KEYS", "build_report"]

SECTION_KEYS = (
    "verdict",
    "about",
    "provenance",
    "model",
    "deviations",
    "paper-figures",
    "comparison",
    "frontier",
    "fairness",
    "heatmaps",
    "roa",
    "montecarlo",
    "chattering",
    "super-twisting",
    "adaptation",
    "learning",
    "arm",
    "arm-frontier",
    "realism",
    "failures",
    "appendix",
)
"""Anchor ids of the report's sections, in order (a section that does not apply to the study
is left out, :mod:`reports.assemble.scope`)."""

TITLES = {
    "about": "About this report",
    "verdict": "Verdict",
    "provenance": "Provenance",
    "model": "Model and parameters",
    "deviations": "Deviations from the paper",
    "paper-figures": "The paper's Fig. 4–7, nominal scenario",
    "comparison": "Comparison per controller",
    "frontier": "Robustness–effort frontiers and equal information",
    "fairness": "Gains or structure: paired counts and equal-budget tuning",
    "heatmaps": "Mass factor × initial angle",
    "roa": "Region of attraction",
    "montecarlo": "Monte Carlo",
    "chattering": "Chattering",
    "super-twisting": "Super-twisting: its certificate and the sample period",
    "adaptation": "Adaptation: ablation and gain sweep",
    "learning": "What the fuzzy systems learn",
    "arm": "A second plant: the two-link arm",
    "arm-frontier": "The arm's robustness–effort frontiers",
    "realism": "Under real conditions",
    "failures": "Failures",
    "appendix": "Appendix: every failed run, configs and manifests",
}
"""Each section's heading."""

HTML_ONLY = ("provenance", "appendix")
"""Sections of reference material: in report.html (collapsed), not in report.pdf."""


def _companion(companion: Companion) -> ResultSet | None:
    """The results of a companion folder; None when a linked one holds none.

    Raises
    ------
    FileNotFoundError
        If a folder given as an argument is not a results folder.
    """
    if (companion.folder / "metrics.parquet").is_file():
        return load_result_set(companion.folder)
    if companion.source == "argument":
        raise FileNotFoundError(
            f"{companion.folder}: no metrics.parquet (is this a results folder?)"
        )
    return None


def _provenance(sets: dict[str, ResultSet]) -> Section:
    section = Section("provenance", TITLES["provenance"], in_pdf=False)
    section.add(provenance.folders_table(sets))
    section.add(*(Paragraph(text) for text in provenance.package_differences(sets)))
    main = sets["main"]
    section.add(provenance.manifest_table(main.manifest, "main"))
    if not isinstance(main.manifest.get("config_text"), str):
        section.note("The main manifest holds no config text.")
    return section


def _appendix(sets: dict[str, ResultSet]) -> Section:
    section = Section("appendix", TITLES["appendix"], in_pdf=False)
    section.add(
        Paragraph(
            "Each results folder holds its own config.toml and manifest.json: "
            + "; ".join(f"{role}: {result.path}" for role, result in sets.items())
            + "."
        )
    )
    main = sets["main"].metrics
    if "success" in main and (~main["success"]).any():
        section.add(failures.failure_list(main, scenario_axes(main, sets["main"].record.axes)))
    for role, result in sets.items():
        text = result.manifest.get("config_text")
        if isinstance(text, str):
            sha = result.manifest.get("config_sha256", "")
            section.add(
                Preformatted(
                    f"Config of the {role} results (sha256 {sha})", text, key=f"config-{role}"
                )
            )
        section.add(
            Preformatted(
                f"Manifest of the {role} results ({result.path / 'manifest.json'})",
                provenance.manifest_json(result.manifest),
                key=f"manifest-{role}",
            )
        )
    return section


def _model(main: ResultSet, information: bool) -> Section:
    section = Section("model", TITLES["model"])
    plants = [get_plant(name) for name in main.record.simulation.get("plants", ["paper"])]
    track = any(plant.track_states for plant in plants)
    causes = "; ".join(
        dict.fromkeys(
            [
                FAILURE_CAUSES[int(FailureCause.NONFINITE_STATE)],
                *(plant.limit_cause for plant in plants),
                FAILURE_CAUSES[int(FailureCause.SINGULAR_GAIN)],
                FAILURE_CAUSES[int(FailureCause.NONFINITE_CONTROL)],
                *([FAILURE_CAUSES[int(FailureCause.OFF_TRACK)]] if track else []),
            ]
        )
    )
    described = " ".join(
        f"Plant {plant.name!r}, the {plant.description} ({plant.citation}): {plant.equation}."
        for plant in plants
    )
    section.add(
        Paragraph(
            f"{described} Controllers run at Ts with a zero-order hold on the plant integrated "
            f"by RK4. A run ends as a failure on the first of: {causes} "
            "(study.sim.result.FAILURE_CAUSES and each plant's bounds, also exceptions raised by a "
            "run)."
        )
    )
    section.add(
        provenance.plant_table(main.record.simulation.get("plants", ["paper"])),
        provenance.simulation_table(main.record),
        # every parameter as the manifest records it: reference material, report.html only
        dataclasses.replace(provenance.controller_table(main.record), in_pdf=False),
    )
    if information:  # without the frontier section, what each controller is given is here
        section.add(information_table(main.record.controllers))
    return section


def _deviations() -> Section:
    section = Section("deviations", TITLES["deviations"])
    table = provenance.deviation_table()
    if table is None:
        return section.note(
            "afsmc.deviations is not available in this installation; no table "
            "of deviations can be shown."
        )
    return section.add(table)


def _nominal(main: ResultSet) -> dict:
    series = {}
    for label, run_id in nominal_run_ids(main.metrics).items():
        frame = main.timeseries(run_id)
        if frame is not None and len(frame) > 1:
            series[label] = frame
    return series


def _input_unit(main: ResultSet) -> str:
    """The unit of the study's plants' inputs (N for the pendulum; N m for the arm's torques)."""
    return input_unit(main.record.simulation.get("plants", ["paper"]))


def _paper_figures(series: dict) -> Section:
    return Section("paper-figures", TITLES["paper-figures"]).add(*paper_figures(series))


def _heatmaps(main: ResultSet, axes: list) -> Section:
    return Section("heatmaps", TITLES["heatmaps"]).add(*mass_angle_heatmaps(main.metrics, axes))


def _declared(information: dict[str, str] | None) -> tuple[tuple[str, str], ...]:
    return tuple(sorted((information or {}).items()))


def _frontier(main: ResultSet, result: ResultSet, key: str = "frontier") -> Section:
    """The frontier section of ``main`` from the frontier study ``result``; ``key`` names it
    (``"arm-frontier"``: the arm's, beside the pendulum's) and prefixes its anchors."""
    section = Section(key, TITLES[key])
    if key == "frontier":
        section.add(information_table(main.record.controllers))
    else:  # a second frontier (the arm's): its long information table in report.html only
        table = information_table(main.record.controllers, key=f"table-information-{key}-main")
        section.add(dataclasses.replace(table, in_pdf=False))
    folder = result.path
    points = frontier.frontier_points(result.metrics, result.record, main.record)
    unit = input_unit(result.record.simulation.get("plants", ["paper"]))
    if points.empty or not any(c.swept for c in result.record.controllers):
        return section.note(f"{folder}: no controller family is swept; no frontier to draw.")
    table_file = result.path / "frontier-points.csv"
    with contextlib.suppress(OSError):  # a read-only folder: the report is built all the same
        write_bytes_atomic(table_file, points.to_csv(index=False).encode("utf-8"))
    section.add(
        Paragraph(
            f"Frontier study: {result.path} ({len(result.metrics)} runs, "
            f"{int(points['n'].max())} scenarios per gain); the per-gain table is "
            f"{table_file.name} in that folder."
        ),
        *(Paragraph(text) for text in frontier.frontier_sentences(points, unit)),
        frontier.frontier_table(points, unit, key=f"table-{key}"),
        *frontier.frontier_figures(points, unit, prefix=f"fig-{key}"),
    )
    known = {_declared(c.information) for c in main.record.controllers}
    added = [c for c in result.record.controllers if _declared(c.information) not in known]
    if added:
        section.add(
            information_table(
                added,
                key=f"table-information-{key}",
                title="What the frontier's other contenders are given",
            )
        )
    return section


def _roa(roa: ResultSet, afsmc: bool) -> Section:
    section = Section("roa", TITLES["roa"])
    figure = roa_figure(roa.metrics)
    if figure is None:
        return section.note(f"{roa.path}: the table has no q1_0 / q2_0 / success columns.")
    from reports.sections import gain_predictors, roa_interventions

    section.add(Paragraph(f"Region-of-attraction study: {roa.path} ({len(roa.metrics)} runs)."))
    section.add(figure)
    # the AFSMC diagnostics (λ_min(G Ĝ⁻¹), its starting point) only where the study runs it
    if afsmc and "afsmc" in set(roa.metrics["controller"]):
        grid = gain_alignment.alignment_grid(roa.metrics, "afsmc")
        section.add(
            gain_alignment.alignment_figure(grid, "afsmc"),
            Paragraph(gain_alignment.alignment_sentence(grid, "afsmc")),
        )
        scored = gain_predictors.predictor_grids(roa, "afsmc")
        section.add(
            gain_predictors.predictor_table(scored),
            *(Paragraph(gain_predictors.predictor_sentence(g, c)) for c, g in scored.items()),
        )
        sentence = roa_interventions.intervention_sentence(roa.metrics, "afsmc")
        if sentence is not None:
            section.add(
                roa_interventions.intervention_figure(roa.metrics, "afsmc"),
                roa_interventions.intervention_table(roa.metrics, "afsmc"),
                Paragraph(sentence),
            )
    return section.add(
        roa_table(roa.metrics),
        failures.failure_summary(
            roa.metrics, "table-roa-failures", "Failures on the initial-angle grid"
        ),
    )


def _montecarlo(source: ResultSet, reference: str, equivalence: float) -> Section:
    section = Section("montecarlo", TITLES["montecarlo"])
    section.add(Paragraph(f"Sampled study: {source.path}."))
    section.add(montecarlo.cdf_figure(source.metrics), montecarlo.success_table(source.metrics))
    return section.add(
        montecarlo.population_table(source.metrics, reference, equivalence=equivalence)
    )


def _chattering(main: ResultSet, series: dict) -> Section:
    section = Section("chattering", TITLES["chattering"])
    nominal = main.metrics[main.metrics["run_id"].isin(nominal_run_ids(main.metrics).values())]
    return section.add(
        chattering.zoom_figure(series, _input_unit(main)),
        chattering.spectrum_figure(series, _input_unit(main)),
        chattering.chatter_table(nominal, series),
    )


def _super_twisting() -> Section:
    return Section("super-twisting", TITLES["super-twisting"]).add(*super_twisting_blocks())


def _adaptation(
    main: ResultSet, pair: tuple[str, str] | None, ablation: ResultSet | None
) -> Section:
    section = Section("adaptation", TITLES["adaptation"])
    if pair is not None:
        paired = adaptation.paired_findings(main.metrics, *pair)
        section.add(*(Paragraph(text) for text in paired.sentences))
    if ablation is None:
        return section
    section.add(Paragraph(f"Ablation study: {ablation.path} ({len(ablation.metrics)} runs)."))
    found = adaptation.ablation_findings(ablation.metrics, ablation.record)
    section.add(*(Paragraph(text) for text in found.sentences))
    section.add(*(Paragraph(text) for text in gain_effects(ablation.metrics)))
    # the PDF keeps each family's grid; the per-parameter tables (pooled) are in report.html
    tables = [
        t if t.key.startswith("table-ablation-grid") else dataclasses.replace(t, in_pdf=False)
        for t in found.tables
    ]
    return section.add(*found.figures, *tables)


def _realism(result: ResultSet) -> Section:
    section = Section("realism", TITLES["realism"])
    if "plant" not in result.metrics.columns:
        return section.note(f"{result.path}: the table has no plant column (not a realism study).")
    section.add(Paragraph(f"Realism study: {result.path} ({len(result.metrics)} runs)."))
    return section.add(
        *realism.realism_blocks(result.metrics, hardware.chatter_cutoff(result.manifest))
    )


def _failures(sets: dict[str, ResultSet]) -> Section:
    main = sets["main"]
    section = Section("failures", TITLES["failures"])
    n_failed = int((~main.metrics["success"]).sum()) if "success" in main.metrics else 0
    section.add(failures.failure_summary(main.metrics))
    if n_failed:
        section.add(
            Paragraph(
                f"Every one of the {n_failed} failed runs is listed, by controller "
                "and cause, in the appendix (table 'Every failed run')."
            )
        )
    if "ablation" in sets:
        section.add(
            failures.failure_summary(
                sets["ablation"].metrics,
                "table-ablation-failures",
                "Failed runs of the ablation study",
                only_failing=True,
            )
        )
    return section


def _verdict(main: ResultSet, real: ResultSet | None) -> Section:
    """The verdict with the study's [report] settings (reference, equivalence, within_cell)."""
    report = main.record.report
    return verdict_section(
        main.metrics,
        real=real.metrics if real is not None else None,
        reference=report.reference,
        equivalence=report.equivalence,
        within_cell=report.within_cell,
    )


def _challengers(metrics: pd.DataFrame, reference: str) -> tuple[str, ...]:
    """Who the fairness section pairs with the reference: LQR and the frozen fuzzy SMC when
    the study runs them, else every other controller."""
    labels = [label for label in dict.fromkeys(metrics["controller"]) if label != reference]
    preferred = tuple(label for label in ("lqr", "fsmc") if label in labels)
    return preferred or tuple(labels)


def _plan(
    main: ResultSet,
    loaded: Mapping[str, ResultSet],
    tune: pd.DataFrame | None,
    tune_folder: Path | None,
    series: dict,
) -> tuple[dict[str, Callable[[], Section]], list[Omission]]:
    """The builder of each section that applies, and why each other one is left out."""
    record = main.record
    reference = record.report.reference
    axes = scenario_axes(main.metrics, record.axes)
    keys = {axis.key for axis in axes}
    real = loaded.get("realism")
    fronts = loaded.get("frontier")
    roa = loaded.get("roa")
    ablation = loaded.get("ablation")
    sampled = main if montecarlo.is_sampled(main.metrics) else loaded.get("montecarlo")
    if sampled is not None and not montecarlo.is_sampled(sampled.metrics):
        sampled = None
    afsmc = runs_controller(record, "afsmc")
    learning = {
        reference: loaded[role].metrics
        for role, reference in (("learning", "exciting"), ("learning-paper", "paper"))
        if role in loaded
    }
    pair = adaptation_pair(record)
    challengers = _challengers(main.metrics, reference)
    paired = reference in set(main.metrics["controller"]) and bool(challengers)
    no_series = (
        "no nominal run's time series is stored (no nominal scenario, or output.timeseries = false)"
    )
    rules: list[tuple[str, str | None, Callable[[], Section]]] = [
        ("verdict", None, lambda: _verdict(main, real)),
        ("provenance", None, lambda: _provenance({"main": main, **loaded})),
        ("model", None, lambda: _model(main, information=fronts is None)),
        ("deviations", None, _deviations),
        ("paper-figures", None if series else no_series, lambda: _paper_figures(series)),
        (
            "comparison",
            None,
            lambda: Section("comparison", TITLES["comparison"]).add(
                *comparison_tables(main.metrics, axes, _input_unit(main))
            ),
        ),
        (
            "frontier",
            None if fronts is not None else "no frontier study (--frontier DIR)",
            lambda: _frontier(main, fronts),  # type: ignore[arg-type]
        ),
        (
            "fairness",
            None
            if paired or tune is not None
            else f"no controller to pair with {reference} and no tuning results (--tune DIR)",
            lambda: pareto.fairness_section(
                main.metrics, tune, tune_folder, reference=reference, challengers=challengers
            ),
        ),
        (
            "heatmaps",
            None
            if {"mass", "q0"} & keys
            else "neither the mass factor nor the initial angle varies",
            lambda: _heatmaps(main, axes),
        ),
        (
            "roa",
            None if roa is not None else "no region-of-attraction study (--roa DIR)",
            lambda: _roa(roa, afsmc),  # type: ignore[arg-type]
        ),
        (
            "montecarlo",
            None if sampled is not None else "no Monte Carlo study (--montecarlo DIR)",
            lambda: _montecarlo(
                sampled,  # type: ignore[arg-type]
                reference,
                record.report.equivalence,
            ),
        ),
        ("chattering", None if series else no_series, lambda: _chattering(main, series)),
        (
            "super-twisting",
            None
            if runs_controller(record, "sta-smc")
            else "the study runs no super-twisting controller (sta-smc)",
            _super_twisting,
        ),
        (
            "adaptation",
            None
            if pair is not None or ablation is not None
            else "no afsmc controller with an adaptation-off twin, no ablation study "
            "(--ablation DIR)",
            lambda: _adaptation(main, pair, ablation),
        ),
        (
            "learning",
            None if afsmc or learning else "the study runs no afsmc controller",
            lambda: learning_section(learning),
        ),
        (
            "arm",
            None if "arm" in loaded else "no arm study (--arm DIR)",
            lambda: arm_section(loaded["arm"], "arm", TITLES["arm"]),
        ),
        (
            "arm-frontier",
            None
            if "arm" in loaded and "arm-frontier" in loaded
            else "no arm study and arm frontier study (--arm DIR --arm-frontier DIR)",
            lambda: _frontier(loaded["arm"], loaded["arm-frontier"], "arm-frontier"),
        ),
        (
            "realism",
            None if real is not None else "no realism study (--realism DIR)",
            lambda: _realism(real),  # type: ignore[arg-type]
        ),
        ("failures", None, lambda: _failures({"main": main, **loaded})),
        ("appendix", None, lambda: _appendix({"main": main, **loaded})),
    ]
    builders = {key: build for key, reason, build in rules if reason is None}
    omitted = [Omission(key, TITLES[key], reason) for key, reason, _ in rules if reason]
    return builders, omitted


def build_report(
    results_dir: str | Path,
    roa_dir: str | Path | None = None,
    ablation_dir: str | Path | None = None,
    realism_dir: str | Path | None = None,
    tune_dir: str | Path | None = None,
    jobs: int | None = None,
    frontier_dir: str | Path | None = None,
    montecarlo_dir: str | Path | None = None,
    learning_dir: str | Path | None = None,
    learning_paper_dir: str | Path | None = None,
    arm_dir: str | Path | None = None,
    arm_frontier_dir: str | Path | None = None,
    note: Callable[[str], None] | None = None,
) -> Path:
    """Build ``report.html`` and ``report.pdf`` in ``results_dir``.

    Each companion results folder (``roa_dir``, ``ablation_dir``, ``realism_dir``,
    ``frontier_dir``, ``montecarlo_dir``, ``learning_dir``, ``learning_paper_dir``, ``arm_dir``,
    ``arm_frontier_dir``) defaults to the folder the study's manifest links (``companions``, as
    the main job writes them), and to none otherwise: a sibling folder the manifest does not
    link is not read, and the section it would feed is left out.

    Parameters
    ----------
    results_dir : str or Path
        The main results folder (``metrics.parquet``, ``timeseries/``, ``manifest.json``).
    roa_dir : str or Path, optional
        The region-of-attraction results folder.
    ablation_dir : str or Path, optional
        The ablation results folder.
    realism_dir : str or Path, optional
        The realism results folder.
    tune_dir : str or Path, optional
        ``afsmc-study tune`` results (``pareto.parquet``); default the one the manifest
        links (the "fairness" section keeps only its paired counts without it).
    jobs : int, optional
        Processes building the sections (default: every CPU,
        :func:`reports.assemble.parallel.report_jobs`; at most one per section; the report is
        the same for any number).
    frontier_dir : str or Path, optional
        The frontier results folder.
    montecarlo_dir : str or Path, optional
        The Monte Carlo results folder.
    learning_dir : str or Path, optional
        The learning study on the exciting reference.
    learning_paper_dir : str or Path, optional
        The learning study on the paper's reference.
    arm_dir : str or Path, optional
        The arm study, the second plant.
    arm_frontier_dir : str or Path, optional
        The arm's frontier study.
    note : callable, optional
        Receives one line per stage as the build goes (folders read, each section as it is
        built, the HTML, the PDF; ``afsmc-study report`` and ``run`` print them on stderr);
        default none.

    Returns
    -------
    Path
        The path of ``report.html`` (``report.pdf`` is written beside it, and
        ``report-timing.json``, what each stage and section of the build cost:
        :mod:`reports.assemble.timing`).

    Raises
    ------
    FileNotFoundError
        If ``results_dir`` (or a folder given explicitly) is not a results folder.
    IncompleteFolderError
        If ``results_dir`` is not a finished study (:func:`study.store.reading.require_complete`).
    OlderResultsError
        If its manifest (or the ablation folder's) lacks the parameters that ran or the axis
        map (:mod:`reports.data.manifest`).
    """
    clock = StageClock()

    def stage(text: str) -> None:
        if note is not None:
            note(f"report: {text} ({clock.elapsed():.1f} s)")

    require_complete(results_dir)
    main = load_result_set(results_dir)
    record = main.record  # refuse a folder from an older version before any work
    stage(f"read {main.path}, {len(main.metrics):,} runs")
    given = {
        "roa": roa_dir,
        "ablation": ablation_dir,
        "montecarlo": montecarlo_dir,
        "realism": realism_dir,
        "frontier": frontier_dir,
        "learning": learning_dir,
        "learning-paper": learning_paper_dir,
        "arm": arm_dir,
        "arm-frontier": arm_frontier_dir,
        "tune": tune_dir,
    }
    companions = companion_folders(main, given)
    loaded: dict[str, ResultSet] = {}
    used: dict[str, Path] = {}
    for role, companion in companions.items():
        if role == "tune":
            continue
        result = _companion(companion)
        if result is not None and result.path.resolve() != main.path.resolve():
            loaded[role] = result
            used[role] = result.path
    tune_folder = companions["tune"].folder if "tune" in companions else None
    tune = pareto.load_tune_table(tune_folder) if tune_folder is not None else None
    if tune is None and tune_dir is not None:
        raise FileNotFoundError(f"{tune_folder}: no pareto.parquet (is this a tune folder?)")
    if tune is not None and tune_folder is not None:
        used["tune"] = tune_folder
    if used:
        stage(f"read the companions {', '.join(used)}")
    builders, omitted = _plan(main, loaded, tune, tune_folder, _nominal(main))
    # the verdict opens the report (its headline and table), then what the report covers
    keys = list(builders)
    keys.insert(1 if keys and keys[0] == "verdict" else 0, "about")
    html_only = [(keys.index(key) + 1, TITLES[key]) for key in HTML_ONLY if key in builders]
    about = about_section(main, used, companions, omitted, html_only)
    jobs = max(1, min(report_jobs() if jobs is None else jobs, len(builders)))
    built_keys = list(builders)
    timing = ReportTiming(jobs=jobs)
    clock.lap("read")
    stage(f"building {len(builders)} sections on {jobs} process{'es' if jobs > 1 else ''}")
    count = iter(range(1, len(builders) + 1))

    def section_done(index: int) -> None:
        stage(f"section {next(count)}/{len(builders)}: {TITLES[built_keys[index]]}")

    # the costliest first (as the folder's last build measured them), so that no process
    # idles long at the end waiting for another
    order = longest_first(expected_costs(built_keys, read_timing(main.path)))
    built, spent = build_timed_sections(
        list(builders.values()), jobs, done=section_done, order=order
    )
    sections_start = clock.lap("sections").start_s
    workers = {pid: n for n, pid in enumerate(dict.fromkeys(t.pid for t in spent), start=1)}
    timing.sections = [
        SectionTime(
            key,
            TITLES[key],
            t.wall_s,
            t.cpu_s,
            worker=0 if jobs <= 1 else workers[t.pid],
            start_s=max(0.0, clock.since_start(t.start) - sections_start),
        )
        for key, t in zip(built_keys, spent, strict=True)
    ]
    at = keys.index("about")
    sections = [*built[:at], about, *built[at:]]
    study = record.study or main.path.name
    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    subtitle = (
        f"Study '{study}': {len(main.metrics)} runs of {len(main.controllers)} "
        f"controllers from {main.path}. Report generated {now}."
    )
    title = record.report.title
    html = render_html(title, subtitle, sections)
    out = main.path / "report.html"
    out.write_text(html, encoding="utf-8")
    clock.lap("html")
    stage(f"wrote {out}; laying out the PDF")
    printed = render_html(title, subtitle, sections, for_pdf=True)

    def laid_out() -> None:
        clock.lap("pdf-layout")

    pdf = main.path / "report.pdf"
    timing.pages = write_pdf(printed, pdf, base_url=main.path, on_layout=laid_out)
    if clock.stages[-1].stage != "pdf-layout":  # a write_pdf that did not say (a test's stand-in)
        clock.lap("pdf-layout")
    clock.lap("pdf-write")
    stage(f"wrote {pdf}")
    timing.stages = clock.stages
    timing.total_s = sum(s.wall_s for s in clock.stages)
    with contextlib.suppress(OSError):  # the record is for whoever looks: never an error
        timing.write(main.path)
    if note is not None:
        note(f"report: {slowest_text(timing)} ({TIMING_FILE})")
    return out
