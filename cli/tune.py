"""``afsmc-study tune [CONFIG] [--out DIR] [--trials N]``: equal-budget tuning, Pareto fronts.

Loads the tune config (:func:`study.tune_config.load_tune_config`, default ``tune``), tunes every
controller with :func:`study.tune.tune` into ``DIR`` (default ``results/<config name>``) and
prints each controller's chosen point.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from study.tune import tune
from study.tune_config import load_tune_config

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``tune`` arguments to ``parser``."""
    parser.add_argument(
        "config",
        nargs="?",
        default="tune",
        metavar="CONFIG",
        help="tune config file or bundled name (default: tune)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="output folder (default: results/<config name>)",
    )
    parser.add_argument(
        "--trials",
        type=int,
        default=None,
        metavar="N",
        help="trials per controller (default: the config's)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def execute(args: argparse.Namespace) -> int:
    """Run ``afsmc-study tune``; returns the exit code."""
    config = load_tune_config(args.config)
    out = args.out if args.out is not None else Path("results") / Path(args.config).stem
    table = tune(config, out, trials=args.trials, progress=not args.no_progress)
    chosen = table[table["chosen"]]
    for _, row in chosen.iterrows():
        print(
            f"{row['controller']}: trial {row['trial']}, test tail RMS {row['test_rms']:.3g} "
            f"rad, test TV(u) {row['test_tv']:.3g} N, params {row['params']}"
        )
    print(f"wrote {Path(out) / 'pareto.parquet'} and {Path(out) / 'tuned.toml'}")
    return 0
