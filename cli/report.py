"""``afsmc-study report DIR [--roa DIR] [--ablation DIR] [--realism DIR] [--tune DIR]``.

The HTML and PDF report of a results folder and its sibling folders, built by
:func:`reports.report_command.build_report`.
"""

from __future__ import annotations

import argparse

from reports.report_command import build_report

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study report``."""
    parser.add_argument("results", metavar="DIR", help="results folder of a study")
    parser.add_argument(
        "--roa",
        metavar="DIR",
        default=None,
        help="region-of-attraction results (default: DIR/../roa if present)",
    )
    parser.add_argument(
        "--ablation",
        metavar="DIR",
        default=None,
        help="ablation results (default: DIR/../ablation if present)",
    )
    parser.add_argument(
        "--realism",
        metavar="DIR",
        default=None,
        help="realism results (default: DIR/../realism if present)",
    )
    parser.add_argument(
        "--frontier",
        metavar="DIR",
        default=None,
        help="robustness–effort frontier results (default: DIR/../frontier if present)",
    )
    parser.add_argument(
        "--tune",
        metavar="DIR",
        default=None,
        help="afsmc-study tune results (default: DIR/../tune if present)",
    )


def execute(args: argparse.Namespace) -> int:
    """Run ``afsmc-study report``; returns the exit code."""
    html = build_report(
        args.results,
        roa_dir=args.roa,
        ablation_dir=args.ablation,
        realism_dir=args.realism,
        tune_dir=args.tune,
        frontier_dir=args.frontier,
    )
    print(f"wrote {html} and {html.with_suffix('.pdf')}")
    return 0
