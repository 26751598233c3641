"""``afsmc-study paper [--out DIR] [--T SECONDS] [--Ts SECONDS] [--controllers NAMES]``.

The paper's §6 case for every registered controller (:func:`study.paper.run_paper_case`), its
metrics, time series and manifest (:func:`study.paper.write_paper_data`) and Fig. 4–7
(:func:`reports.paper_figures.write_paper_figures`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from reports.paper_figures import write_paper_figures
from study.paper import SUMMARY_COLUMNS, run_paper_case, write_paper_data

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study paper``."""
    parser.add_argument("--out", default="results/paper", help="output folder (results/paper)")
    parser.add_argument("--T", type=float, default=20.0, help="duration, s (20)")
    parser.add_argument("--Ts", type=float, default=1e-3, help="sample period, s (0.001)")
    parser.add_argument(
        "--controllers",
        default=None,
        help="comma-separated registered names (default: all registered controllers)",
    )


def execute(args: argparse.Namespace) -> int:
    """Run §6, write Fig. 4–7 (PNG, SVG), metrics.csv, timeseries.parquet, manifest.json."""
    names = args.controllers.split(",") if args.controllers else None
    results = run_paper_case(names, T=args.T, Ts=args.Ts)
    out = Path(args.out)
    table, series = write_paper_data(results, out, T=args.T, Ts=args.Ts)
    written = write_paper_figures(series, out)
    with pd.option_context("display.width", 120, "display.float_format", "{:.3g}".format):
        print(table[list(SUMMARY_COLUMNS)].to_string(index=False))
    for r in results.values():
        if not r.success:
            print(f"{r.meta['controller']}: {r.message}")
    print(f"wrote {len(written)} figures, metrics.csv, timeseries.parquet, manifest.json to {out}")
    return 0
