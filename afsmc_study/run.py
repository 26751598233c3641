"""``afsmc-study run [CONFIG] [--out DIR] [--jobs N] [--scheduler ADDRESS] [--params FILE]
[--replace] [--max-runs N] [--no-report] [--no-progress]``: a study, or the main job, and its
report.

CONFIG is a path or the name of a bundled config (``smoke`` → ``study/configs/smoke.toml``).
Without CONFIG the command is the main job: it runs ``default`` into ``results/default``, then
each of its companions, the configs :data:`COMPANIONS` names, in that order (each into
``results/<name>``; the default study's manifest links them, and ``results/tune`` when it
holds tuning results), then builds the report of them all
(:func:`reports.assemble.report.build_report`, which reads the linked folders) and prints its
path last.

The parts are the library's: :func:`study.studies.load_studies` validates every config before
anything runs (its matrix at most ``--max-runs`` runs; ``--params tuned.toml`` of
``afsmc-study tune`` merges tuned parameters into the controllers of those labels),
:func:`study.run.runner.run_studies` runs the studies as one stream of runs through one set of
workers, each finished (and its summary printed) as soon as its last run is in, each study as
:func:`study.run.runner.run_study` runs it alone (runs already stored in the results folder
whose fingerprint and files verify are skipped, so an interrupted study resumes where it stopped,
and the others are recomputed with the reason printed; a folder holds one study: another
study's folder is refused unless ``--replace`` moves it aside), and
:func:`study.studies.print_summary` says what it did. Only this module joins a study to its
report.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

from study.config.study_config import StudyConfig, bundled_configs, resolve_config
from study.design.scenarios import MAX_RUNS
from study.errors import UsageError
from study.progress import stage_note
from study.run.runner import StudyJob, StudySummary, run_studies
from study.run.scheduler import check_address, probe_scheduler
from study.store.lock import locked_folders
from study.studies import load_studies, print_summary

__all__ = ["COMPANIONS", "TUNE_FOLDER", "configure", "execute"]

COMPANIONS = (
    "roa",
    "ablation",
    "realism",
    "montecarlo",
    "frontier",
    "learning",
    "learning-paper",
    "arm",
    "arm-frontier",
)
"""Configs run after ``default`` when ``run`` is given no config."""
TUNE_FOLDER = Path("results") / "tune"
"""The tuning results the main job links when they exist (``afsmc-study tune``'s default)."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``run`` arguments to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``run`` sub-command, to which the arguments are added.
    """
    parser.add_argument(
        "config",
        nargs="?",
        default=None,
        metavar="CONFIG",
        help="config file or bundled study config name: "
        f"{', '.join(bundled_configs())} (default: default, then {', '.join(COMPANIONS)}; "
        "the tune configs are afsmc-study tune's)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="results folder (default: results/<config name>)",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: every CPU)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on the dask.distributed scheduler at ADDRESS instead",
    )
    parser.add_argument(
        "--params",
        type=Path,
        default=None,
        metavar="FILE",
        help="tuned.toml of `afsmc-study tune`: parameters merged into the "
        "controllers of those labels (only with a CONFIG)",
    )
    parser.add_argument(
        "--replace",
        action="store_true",
        help="if DIR holds another study, move it aside to DIR.old-<time>",
    )
    parser.add_argument(
        "--max-runs",
        type=int,
        default=MAX_RUNS,
        metavar="N",
        help=f"refuse a config of more than N runs (default {MAX_RUNS:,})",
    )
    parser.add_argument("--no-report", action="store_true", help="do not build the report")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress (a bar on a terminal, else a line per tenth of the runs and one "
        "per stage of the report)",
    )


def _report_builder() -> Callable[..., Any]:
    """:func:`reports.assemble.report.build_report`, imported only when a report is built."""
    from reports.assemble.report import build_report

    return build_report


def _report_path(built: Any) -> str:
    """The report's path from whatever ``build_report`` returned (a path or several)."""
    if isinstance(built, (list, tuple)):
        html = [item for item in built if str(item).endswith(".html")]
        built = html[0] if html else built[0]
    return str(built)


def execute(args: argparse.Namespace) -> int:
    """Run the study (or the main job's: ``default`` and :data:`COMPANIONS`) and build the
    report; return the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code: 1 if a run of any study raised an exception (a diverged run is a
        result, not an error), else 0.
    """
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs: got {args.jobs}, expected an integer ≥ 1")
    max_runs = getattr(args, "max_runs", MAX_RUNS)
    if max_runs < 1:
        raise UsageError(f"--max-runs: got {max_runs}, expected an integer ≥ 1")
    names = [args.config] if args.config is not None else ["default", *COMPANIONS]
    if args.out is not None and len(names) > 1:
        raise UsageError(
            "--out: got a folder without CONFIG, expected it only with a CONFIG "
            "(without one, results go to results/<name>)"
        )
    params = getattr(args, "params", None)
    if params is not None and args.config is None:
        raise UsageError("--params: got a file without CONFIG, expected it only with a CONFIG")
    outs = [
        args.out if args.out is not None else Path("results") / Path(name).stem for name in names
    ]
    for name in names:  # a mistyped name or a tune config refused before any folder is made
        resolve_config(name)
    # every folder locked before any work: of two commands on one folder the first wins
    with locked_folders(outs):
        if args.scheduler is not None:  # a bad address fails in seconds
            probe_scheduler(check_address(args.scheduler))
        configs = load_studies(names, params=params, max_runs=max_runs)
        links = _companion_links(outs) if args.config is None else {}
        studies = [
            StudyJob(config, out, links if i == 0 and links else None)
            for i, (config, out) in enumerate(zip(configs, outs, strict=True))
        ]
        errors = 0

        def summarise(summary: StudySummary, config: StudyConfig) -> None:
            nonlocal errors
            print_summary(summary, config)
            errors += summary.n_errors

        run_studies(
            studies,
            jobs=args.jobs,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            replace=getattr(args, "replace", False),
            on_summary=summarise,
        )
        if not args.no_report:
            note = None if args.no_progress else stage_note
            print(_report_path(_report_builder()(outs[0], note=note)))
    return 1 if errors else 0


def _companion_links(outs: list[Path]) -> dict[str, Path]:
    """The main job's companions, role → folder, for the default study's manifest."""
    links = dict(zip(COMPANIONS, outs[1:], strict=True))
    if (TUNE_FOLDER / "pareto.parquet").is_file():
        links["tune"] = TUNE_FOLDER
    return links
