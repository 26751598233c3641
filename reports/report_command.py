"""``afsmc-study report DIR [--roa DIR] [--ablation DIR] [--realism DIR] [--tune DIR]``.

:func:`build_report` reads the main results folder and, when present, the region-of-attraction,
ablation, Monte Carlo and realism folders (by default the siblings ``DIR/../roa``,
``DIR/../ablation``, ``DIR/../montecarlo`` and ``DIR/../realism``, as the main job writes
them), builds every section from the data, renders one HTML document (report.html) and lays
the same document out as a PDF (report.pdf). A missing sibling folder leaves its section with
a plain note. The tuning results (``afsmc-study tune``; default the sibling ``DIR/../tune``)
feed the "fairness" section (:mod:`reports.pareto`). The command is :mod:`cli.report`, and
``afsmc-study run`` (:mod:`cli.run`) builds the report after a study.
"""

from __future__ import annotations

import contextlib
import datetime
from collections.abc import Callable
from pathlib import Path

from reports import (
    adaptation,
    chattering,
    failures,
    frontier,
    gain_alignment,
    montecarlo,
    pareto,
    provenance,
    realism,
)
from reports.ablation_pairs import gain_effects
from reports.data import ResultSet, load_result_set, nominal_run_ids, scenario_axes
from reports.heatmaps import mass_angle_heatmaps
from reports.html import Paragraph, Preformatted, Section, render_html
from reports.information import information_table
from reports.learning_section import learning_section
from reports.parallel import build_sections
from reports.pdf import write_pdf
from reports.roa import roa_figure, roa_table
from reports.super_twisting import super_twisting_blocks
from reports.tables import comparison_tables
from reports.tracking import paper_figures
from reports.verdict import verdict_section
from study.result import FAILURE_CAUSES
from study.store import require_complete, write_bytes_atomic

__all__ = ["SECTION_KEYS", "build_report"]

SECTION_KEYS = (
    "verdict",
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
    "realism",
    "failures",
    "appendix",
)
"""Anchor ids of the report's sections, in order."""


def _optional(path: str | Path | None, default: Path) -> tuple[ResultSet | None, Path]:
    folder = Path(path) if path is not None else default
    if not (folder / "metrics.parquet").is_file():
        if path is not None:
            raise FileNotFoundError(f"{folder}: no metrics.parquet (is this a results folder?)")
        return None, folder
    return load_result_set(folder), folder


def _provenance(sets: dict[str, ResultSet]) -> Section:
    section = Section("provenance", "Provenance").add(provenance.folders_table(sets))
    section.add(*(Paragraph(text) for text in provenance.package_differences(sets)))
    main = sets["main"]
    section.add(provenance.manifest_table(main.manifest, "main"))
    if not isinstance(main.manifest.get("config_text"), str):
        section.note("The main manifest holds no config text.")
    return section


def _appendix(sets: dict[str, ResultSet]) -> Section:
    section = Section("appendix", "Appendix: every failed run, configs and manifests", in_pdf=False)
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


def _model(main: ResultSet) -> Section:
    section = Section("model", "Model and parameters")
    causes = "; ".join(cause for cause in FAILURE_CAUSES.values() if cause)
    section.add(
        Paragraph(
            "Plant (paper §6): H(q) q̈ + C(q, q̇) + Z(q) = N(q) u + d, the 2-D inverted pendulum "
            "on an XY carriage, angles q = (q1, q2), carriage forces u = (u1, u2) in N, torque "
            "disturbance d in N·m. Controllers run at Ts with a zero-order hold on the plant "
            f"integrated by RK4. A run ends as a failure on the first of: {causes} "
            "(study.result.FAILURE_CAUSES, also exceptions raised by a run)."
        )
    )
    return section.add(
        provenance.plant_table(),
        provenance.simulation_table(main.record),
        provenance.controller_table(main.record),
    )


def _deviations() -> Section:
    section = Section("deviations", "Deviations from the paper")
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


def _paper_figures(series: dict) -> Section:
    section = Section("paper-figures", "The paper's Fig. 4–7, nominal scenario")
    if not series:
        return section.note("No nominal time series is stored; Fig. 4–7 cannot be drawn.")
    return section.add(*paper_figures(series))


def _heatmaps(main: ResultSet, axes: list) -> Section:
    section = Section("heatmaps", "Mass factor × initial angle")
    figures = mass_angle_heatmaps(main.metrics, axes)
    if not figures:
        return section.note("Neither the mass factor nor the initial angle varies in this study.")
    return section.add(*figures)


def _declared(information: dict[str, str] | None) -> tuple[tuple[str, str], ...]:
    return tuple(sorted((information or {}).items()))


def _frontier(main: ResultSet, result: ResultSet | None, folder: Path) -> Section:
    section = Section("frontier", "Robustness–effort frontiers and equal information")
    section.add(information_table(main.record.controllers))
    if result is None:
        return section.note(f"No frontier results at {folder}; the frontiers are skipped.")
    points = frontier.frontier_points(result.metrics, result.record, main.record)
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
        *(Paragraph(text) for text in frontier.frontier_sentences(points)),
        frontier.frontier_table(points),
        *frontier.frontier_figures(points),
    )
    known = {_declared(c.information) for c in main.record.controllers}
    added = [c for c in result.record.controllers if _declared(c.information) not in known]
    if added:
        section.add(
            information_table(
                added,
                key="table-information-frontier",
                title="What the frontier's other contenders are given",
            )
        )
    return section


def _roa(roa: ResultSet | None, folder: Path) -> Section:
    section = Section("roa", "Region of attraction")
    if roa is None:
        return section.note(f"No region-of-attraction results at {folder}; section skipped.")
    figure = roa_figure(roa.metrics)
    if figure is None:
        return section.note(f"{folder}: the table has no q1_0 / q2_0 / success columns.")
    from reports import gain_predictors, roa_interventions

    section.add(figure)
    if "afsmc" in set(roa.metrics["controller"]):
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


def _montecarlo(main: ResultSet, sibling: ResultSet | None, folder: Path) -> Section:
    source = main if montecarlo.is_sampled(main.metrics) else sibling
    section = Section("montecarlo", "Monte Carlo")
    if source is None or not montecarlo.is_sampled(source.metrics):
        return section.note(f"No Monte Carlo results at {folder}; section skipped.")
    section.add(Paragraph(f"Sampled study: {source.path}."))
    return section.add(
        montecarlo.cdf_figure(source.metrics), montecarlo.success_table(source.metrics)
    )


def _chattering(main: ResultSet, series: dict) -> Section:
    section = Section("chattering", "Chattering")
    if not series:
        return section.note("No nominal time series is stored; no chattering figures.")
    nominal = main.metrics[main.metrics["run_id"].isin(nominal_run_ids(main.metrics).values())]
    return section.add(
        chattering.zoom_figure(series),
        chattering.spectrum_figure(series),
        chattering.chatter_table(nominal, series),
    )


def _super_twisting(main: ResultSet) -> Section:
    section = Section("super-twisting", "Super-twisting: its certificate and the sample period")
    if "sta-smc" not in set(main.metrics.get("controller_name", [])):
        return section.note("The study runs no super-twisting controller (sta-smc).")
    return section.add(*super_twisting_blocks())


def _adaptation(main: ResultSet, ablation: ResultSet | None, folder: Path) -> Section:
    section = Section("adaptation", "Adaptation: ablation and gain sweep")
    paired = adaptation.paired_findings(main.metrics)
    section.add(*(Paragraph(text) for text in paired.sentences))
    if ablation is None:
        return section.note(f"No ablation results at {folder}; the sweep is skipped.")
    found = adaptation.ablation_findings(ablation.metrics, ablation.record)
    section.add(*(Paragraph(text) for text in found.sentences))
    section.add(*(Paragraph(text) for text in gain_effects(ablation.metrics)))
    return section.add(*found.figures, *found.tables)


def _realism(result: ResultSet | None, folder: Path) -> Section:
    section = Section("realism", "Under real conditions")
    if result is None:
        return section.note(f"No realism results at {folder}; section skipped.")
    if "plant" not in result.metrics.columns:
        return section.note(f"{folder}: the table has no plant column (not a realism study).")
    return section.add(*realism.realism_blocks(result.metrics))


def _failures(sets: dict[str, ResultSet]) -> Section:
    main = sets["main"]
    section = Section("failures", "Failures")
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


def build_report(
    results_dir: str | Path,
    roa_dir: str | Path | None = None,
    ablation_dir: str | Path | None = None,
    realism_dir: str | Path | None = None,
    tune_dir: str | Path | None = None,
    jobs: int | None = None,
    frontier_dir: str | Path | None = None,
) -> Path:
    """Build ``report.html`` and ``report.pdf`` in ``results_dir``.

    Parameters
    ----------
    results_dir : str or Path
        The main results folder (``metrics.parquet``, ``timeseries/``, ``manifest.json``).
    roa_dir, ablation_dir, realism_dir : str or Path, optional
        Region-of-attraction, ablation and realism folders; default the siblings
        ``results_dir/../roa``, ``results_dir/../ablation`` and ``results_dir/../realism``
        (skipped with a note when absent).
    tune_dir : str or Path, optional
        ``afsmc-study tune`` results (``pareto.parquet``); default the sibling
        ``results_dir/../tune`` (the section keeps only its paired counts when absent).
    frontier_dir : str or Path, optional
        A robustness–effort frontier study (``frontier.toml``); default the sibling
        ``results_dir/../frontier`` (its section keeps only the equal-information table
        when absent).
    jobs : int, optional
        Processes building the sections (default: every CPU, :func:`reports.parallel.report_jobs`;
        the report is the same for any number).

    Returns
    -------
    Path
        The path of ``report.html`` (``report.pdf`` is written beside it).

    Raises
    ------
    FileNotFoundError
        If ``results_dir`` (or a folder given explicitly) is not a results folder.
    IncompleteFolderError
        If ``results_dir`` is not a finished study (:func:`study.store.require_complete`).
    OlderResultsError
        If its manifest (or the ablation folder's) lacks the parameters that ran or the axis
        map (:mod:`reports.manifest`).
    """
    require_complete(results_dir)
    main = load_result_set(results_dir)
    main.record  # noqa: B018 - refuse a folder from an older version before any work
    parent = main.path.resolve().parent
    roa, roa_folder = _optional(roa_dir, parent / "roa")
    ablation, ablation_folder = _optional(ablation_dir, parent / "ablation")
    sampled, sampled_folder = _optional(None, parent / "montecarlo")
    if sampled is not None and sampled.path.resolve() == main.path.resolve():
        sampled = None
    real, realism_folder = _optional(realism_dir, parent / "realism")
    fronts, frontier_folder = _optional(frontier_dir, parent / "frontier")
    tune_folder = Path(tune_dir) if tune_dir is not None else parent / "tune"
    tune = pareto.load_tune_table(tune_folder)
    if tune is None and tune_dir is not None:
        raise FileNotFoundError(f"{tune_folder}: no pareto.parquet (is this a tune folder?)")
    sets = {
        "main": main,
        **({"roa": roa} if roa else {}),
        **({"ablation": ablation} if ablation else {}),
        **({"montecarlo": sampled} if sampled else {}),
        **({"realism": real} if real else {}),
        **({"frontier": fronts} if fronts else {}),
    }
    axes = scenario_axes(main.metrics, main.record.axes)
    series = _nominal(main)
    builders: list[Callable[[], Section]] = [
        lambda: verdict_section(main.metrics, real=real.metrics if real is not None else None),
        lambda: _provenance(sets),
        lambda: _model(main),
        _deviations,
        lambda: _paper_figures(series),
        lambda: Section("comparison", "Comparison per controller").add(
            *comparison_tables(main.metrics, axes)
        ),
        lambda: _frontier(main, fronts, frontier_folder),
        lambda: pareto.fairness_section(main.metrics, tune, tune_folder),
        lambda: _heatmaps(main, axes),
        lambda: _roa(roa, roa_folder),
        lambda: _montecarlo(main, sampled, sampled_folder),
        lambda: _chattering(main, series),
        lambda: _super_twisting(main),
        lambda: _adaptation(main, ablation, ablation_folder),
        learning_section,
        lambda: _realism(real, realism_folder),
        lambda: _failures(sets),
        lambda: _appendix(sets),
    ]
    sections = build_sections(builders, jobs)
    study = str(main.manifest.get("study", main.path.name))
    now = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    subtitle = (
        f"Study '{study}': {len(main.metrics)} runs of {len(main.controllers)} "
        f"controllers from {main.path}. Report generated {now}."
    )
    title = "Adaptive fuzzy sliding mode control: study report"
    html = render_html(title, subtitle, sections)
    out = main.path / "report.html"
    out.write_text(html, encoding="utf-8")
    printed = render_html(title, subtitle, sections, for_pdf=True)
    write_pdf(printed, main.path / "report.pdf", base_url=main.path)
    return out
