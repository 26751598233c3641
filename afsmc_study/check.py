"""``afsmc-study check DIR [--thresholds FILE] [--draft FILE]``: thresholds on a results folder.

The bounds are the study's own, ``reports/thresholds/<study>.toml`` with the study named by
the folder's manifest (:func:`reports.check.threshold_files.thresholds_for`), unless
``--thresholds`` names a file; every check is evaluated by :func:`reports.check.folder.evaluate`
and printed by :func:`reports.check.folder.format_results`. Exit 1 if any check fails, 2 on a bad
file. ``--draft FILE`` writes :func:`reports.check.threshold_files.draft_thresholds` instead.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from reports.check.folder import evaluate, format_results
from reports.check.threshold_files import draft_thresholds, thresholds_for
from reports.check.thresholds import load_thresholds
from reports.data.result_set import load_result_set
from study.store.reading import require_complete

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study check``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``check`` sub-command, to which the arguments are added.
    """
    parser.add_argument("results", metavar="DIR", help="results folder of a study")
    parser.add_argument(
        "--thresholds",
        metavar="FILE",
        default=None,
        help="thresholds file (default: reports/thresholds/<study>.toml, the study named in "
        "DIR's manifest)",
    )
    parser.add_argument(
        "--draft",
        metavar="FILE",
        default=None,
        help="instead of checking, write a draft thresholds file for DIR's study to FILE "
        "(margin policy of reports/check/threshold_files.py; read it before committing it)",
    )


def execute(args: argparse.Namespace) -> int:
    """Run ``afsmc-study check``: 0 if every check passes, 1 if one fails.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code: 0 if every check passes (and after writing ``--draft``), 1 if one
        fails.
    """
    require_complete(args.results)
    if getattr(args, "draft", None):
        Path(args.draft).write_text(draft_thresholds(args.results), encoding="utf-8")
        print(f"wrote {args.draft}")
        return 0
    loaded = load_result_set(args.results)
    study = loaded.manifest.get("study")
    path = args.thresholds if args.thresholds is not None else thresholds_for(study)
    thresholds = load_thresholds(path)
    results = [evaluate(t, loaded.metrics, thresholds.file) for t in thresholds.checks]
    note = f"thresholds: {thresholds.file}"
    if thresholds.study is not None and study is not None and study != thresholds.study:
        note += (
            f"\nnote: the bounds were set for study {thresholds.study!r}; {args.results} holds "
            f"study {study!r}"
        )
    print(format_results(results, note))
    return 0 if all(r.passed for r in results) else 1
