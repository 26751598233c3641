"""``afsmc-study report DIR [--roa DIR] [--ablation DIR] [--montecarlo DIR] [--realism DIR]
[--frontier DIR] [--learning DIR] [--learning-paper DIR] [--arm DIR] [--arm-frontier DIR]
[--tune DIR] [--no-progress]``.

The HTML and PDF report of a results folder, built by
:func:`reports.assemble.report.build_report`. Companion folders are the ones given here, else
the ones the study's manifest links (the main job links its own); a sibling folder neither
names is not read. While it builds (20–45 s for the main job), a line per stage is printed on
stderr (the folders read, each section as it is done, the HTML, the PDF) unless
``--no-progress``.
"""

from __future__ import annotations

import argparse

from reports.assemble.report import build_report
from study.progress import stage_note

__all__ = ["configure", "execute"]

_COMPANIONS = (
    ("roa", "region-of-attraction results"),
    ("ablation", "ablation results"),
    ("montecarlo", "Monte Carlo results"),
    ("realism", "realism results"),
    ("frontier", "robustness–effort frontier results"),
    ("learning", "learning study results, exciting reference"),
    ("learning-paper", "learning study results, the paper's reference"),
    ("arm", "arm study results (the second plant)"),
    ("arm-frontier", "the arm's frontier study results"),
    ("tune", "afsmc-study tune results"),
)


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study report``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``report`` sub-command, to which the arguments are added.
    """
    parser.add_argument("results", metavar="DIR", help="results folder of a study")
    for role, what in _COMPANIONS:
        parser.add_argument(
            f"--{role}",
            metavar="DIR",
            default=None,
            help=f"{what} (default: the folder DIR's manifest links, if any)",
        )
    parser.add_argument(
        "--no-progress", action="store_true", help="print no line per stage of the build"
    )


def execute(args: argparse.Namespace) -> int:
    """Run ``afsmc-study report``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code, 0 once report.html and report.pdf are written.
    """
    html = build_report(
        args.results,
        roa_dir=args.roa,
        ablation_dir=args.ablation,
        realism_dir=args.realism,
        tune_dir=args.tune,
        frontier_dir=args.frontier,
        montecarlo_dir=args.montecarlo,
        learning_dir=args.learning,
        learning_paper_dir=args.learning_paper,
        arm_dir=args.arm,
        arm_frontier_dir=args.arm_frontier,
        note=None if getattr(args, "no_progress", False) else stage_note,
    )
    print(f"wrote {html} and {html.with_suffix('.pdf')}")
    return 0
