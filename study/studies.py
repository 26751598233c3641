"""The studies a command runs: load and validate them all first, then say what one run did.

:func:`load_studies` loads every config (a path or a bundled name), merges tuned parameters,
and expands each matrix (at most ``max_runs`` runs), so that a bad config stops the command
before anything runs; :func:`print_summary` prints what :func:`study.run.runner.run_study` did. The
command ``afsmc-study run`` (:mod:`afsmc_study.run`) joins them with the report.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from study.config.study_config import StudyConfig, load_config
from study.design.scenarios import MAX_RUNS, count_runs, expand_runs
from study.errors import UsageError
from study.run.runner import StudySummary
from study.tune.tuned_params import apply_tuned

__all__ = ["load_studies", "print_summary"]


def load_studies(
    names: Sequence[str | Path], *, params: str | Path | None = None, max_runs: int = MAX_RUNS
) -> list[StudyConfig]:
    """Load and validate every study of ``names`` before any of them runs.

    Parameters
    ----------
    names : sequence of str or Path
        Config files or bundled config names (``smoke`` → ``study/configs/smoke.toml``).
    params : str or Path, optional
        A ``tuned.toml`` of ``afsmc-study tune`` merged into every config
        (:func:`study.tune.tuned_params.apply_tuned`).
    max_runs : int
        The most runs a config's matrix may have.

    Returns
    -------
    list of StudyConfig
        The validated configs, in the order of ``names``, their matrices expanded once.

    Raises
    ------
    UsageError
        If a config is invalid (a :class:`study.config.study_config.ConfigError`), the tuned file
        does not fit it, or a matrix has more than ``max_runs`` runs.
    """
    configs = [load_config(name) for name in names]
    if params is not None:
        configs = [apply_tuned(config, params) for config in configs]
    for config in configs:
        n_runs = count_runs(config)
        if n_runs > max_runs:
            raise UsageError(
                f"{config.file}: the matrix has {n_runs:,} runs, expected at "
                f"most --max-runs = {max_runs:,} (raise --max-runs to allow it)"
            )
        expand_runs(config)
    return configs


def print_summary(summary: StudySummary, config: StudyConfig) -> None:
    """Print one line on what a study run did, then why runs were recomputed, and its first error.

    Parameters
    ----------
    summary : StudySummary
        What :func:`study.run.runner.run_study` returned.
    config : StudyConfig
        The study's config (its name heads the line).
    """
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
