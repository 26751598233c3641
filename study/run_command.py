"""``afsmc-study run [CONFIG] [--out DIR] [--jobs N] [--scheduler ADDRESS] [--params FILE]
[--replace] [--max-runs N]``.

CONFIG is a path or the name of a bundled config (``smoke`` → ``study/configs/smoke.toml``).
Without CONFIG the command runs ``default`` into ``results/default`` and its companions
``roa``, ``ablation``, ``realism`` and ``montecarlo`` (each into ``results/<name>``), then
builds the report
(:func:`reports.report_command.build_report`, when installed) and prints its path last.
Every config is validated before anything runs (its matrix at most ``--max-runs`` runs);
runs already stored in the results folder whose fingerprint and files verify are skipped, so
an interrupted study resumes where it stopped, and the others are recomputed with the reason
printed. A folder holds one study: another study's folder is refused unless ``--replace``
moves it aside.
``--params tuned.toml`` (written by ``afsmc-study tune``) merges tuned parameters into the
controllers of those labels (:func:`study.tuned_params.apply_tuned`).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import Any

from study.config import StudyConfig, load_config
from study.errors import UsageError
from study.lock import FolderLock
from study.runner import StudySummary, run_study
from study.scenarios import MAX_RUNS, count_runs, expand_runs
from study.scheduler import check_address, probe_scheduler

__all__ = ["COMPANIONS", "configure", "execute"]

COMPANIONS = ("roa", "ablation", "realism", "montecarlo")
"""Configs run after ``default`` when ``run`` is given no config."""


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``run`` arguments to ``parser``."""
    parser.add_argument(
        "config",
        nargs="?",
        default=None,
        metavar="CONFIG",
        help="config file or bundled config name (default: default, then "
        f"{' and '.join(COMPANIONS)})",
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
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _print_summary(summary: StudySummary, config: StudyConfig) -> None:
    diverged = summary.n_failed - summary.n_errors
    print(
        f"{config.name}: {summary.n_runs} runs ({summary.n_computed} computed, "
        f"{summary.n_skipped} already stored), {diverged} diverged, "
        f"{summary.n_errors} raised, wall time {summary.wall_time:.1f} s → {summary.path}"
    )
    if summary.moved_aside is not None:
        print(f"  the folder held another study: moved aside to {summary.moved_aside}")
    for reason, count in sorted(summary.recomputed.items()):
        print(f"  recomputed {count}: {reason}")
    if summary.n_errors:
        table = summary.table
        first = table[table["cause"] == "exception"].iloc[0]
        print(
            f"  first error: run {first['run_id']} ({first['controller']}): {first['message']}",
            file=sys.stderr,
        )


def _report_builder() -> Any | None:
    try:
        module = importlib.import_module("reports.report_command")
    except ModuleNotFoundError as exc:
        if exc.name not in ("reports.report_command", "reports"):
            raise
        return None
    return getattr(module, "build_report", None)


def _report_path(built: Any) -> str:
    """The report's path from whatever ``build_report`` returned (a path or several)."""
    if isinstance(built, (list, tuple)):
        html = [item for item in built if str(item).endswith(".html")]
        built = html[0] if html else built[0]
    return str(built)


def execute(args: argparse.Namespace) -> int:
    """Run the study (or the default three) and build the report; return the exit code."""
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
    if args.scheduler is not None:  # a bad address fails in seconds, before anything else
        probe_scheduler(check_address(args.scheduler))
    if args.out is not None:
        FolderLock.check_free(args.out)  # a second writer stops before validating anything
    configs = [load_config(name) for name in names]  # validate everything before any run
    if getattr(args, "params", None) is not None:
        if args.config is None:
            raise UsageError("--params: got a file without CONFIG, expected it only with a CONFIG")
        from study.tuned_params import apply_tuned

        configs = [apply_tuned(configs[0], args.params)]
    for config in configs:
        n_runs = count_runs(config)
        if n_runs > max_runs:
            raise UsageError(
                f"{config.file}: the matrix has {n_runs:,} runs, expected at "
                f"most --max-runs = {max_runs:,} (raise --max-runs to allow it)"
            )
        expand_runs(config)
    outs = [
        args.out if args.out is not None else Path("results") / Path(name).stem
        for name, config in zip(names, configs, strict=True)
    ]
    errors = 0
    for config, out in zip(configs, outs, strict=True):
        summary = run_study(
            config,
            out,
            jobs=args.jobs,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            replace=getattr(args, "replace", False),
        )
        _print_summary(summary, config)
        errors += summary.n_errors
    if not args.no_report:
        build_report = _report_builder()
        if build_report is None:
            print("report: reports.report_command is not installed; skipped")
        else:
            extra = (
                {"roa_dir": outs[1], "ablation_dir": outs[2], "realism_dir": outs[3]}
                if args.config is None
                else {}
            )
            print(_report_path(build_report(outs[0], **extra)))
    return 1 if errors else 0
