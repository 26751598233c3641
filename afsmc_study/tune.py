"""``afsmc-study tune [CONFIG] [--out DIR] [--trials-per-dimension N] [--check-dimensions]
[--no-progress]``: equal-budget tuning.

Loads the tune config (:func:`study.tune.config.load_tune_config`, default ``tune``), tunes every
controller with :func:`study.tune.search.tune` into ``DIR`` (default ``results/<config name>``) and
prints each controller's point chosen on validation (with its test outcome and the test
spread across seeds), or that it has no point within the effort cap on validation. With
``--check-dimensions`` it tunes nothing and prints the effect of each searched parameter on
the training objectives (:mod:`study.tune.sensitivity`), exiting with 1 if one is inert.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from study.config.study_config import bundled_configs, resolve_config
from study.errors import import_extra
from study.store.lock import locked_folders
from study.tune.choice import tuned_summary
from study.tune.config import TuneConfig, load_tune_config
from study.tune.search import SUMMARY_FILE, tune
from study.tune.sensitivity import INERT_TOLERANCE, dimension_effects

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``tune`` arguments to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``tune`` sub-command, to which the arguments are added.
    """
    parser.add_argument(
        "config",
        nargs="?",
        default="tune",
        metavar="CONFIG",
        help="tune config file or bundled tune config name: "
        f"{', '.join(bundled_configs('tune'))} (default: tune)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="output folder (default: results/<config name>)",
    )
    parser.add_argument(
        "--trials-per-dimension",
        type=int,
        default=None,
        metavar="N",
        help="trials per searched parameter; a controller gets N × its parameters "
        "(default: the config's)",
    )
    parser.add_argument(
        "--check-dimensions",
        action="store_true",
        help="tune nothing: print how much each searched parameter changes the training "
        "objectives over its range, and exit with 1 if one is inert",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def execute(args: argparse.Namespace) -> int:
    """Run ``afsmc-study tune``; returns the exit code.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code: 0 after tuning; with ``--check-dimensions``, 1 if a searched
        parameter is inert, else 0.
    """
    if args.check_dimensions:
        return _check_dimensions(load_tune_config(args.config))
    import_extra("optuna", "tune", "afsmc-study tune")  # before any folder is made
    resolve_config(args.config, kind="tune")  # so is a mistyped name, or a study config
    out = args.out if args.out is not None else Path("results") / Path(args.config).stem
    # the folder locked before any work: a second tune on it is refused at once
    with locked_folders([Path(out)]):
        config = load_tune_config(args.config)
        table = tune(
            config,
            out,
            trials_per_dimension=args.trials_per_dimension,
            progress=not args.no_progress,
        )
    summary = tuned_summary(table)
    print(
        f"effort cap: {config.budget_controller}'s paper-gain validation TV(u) = "
        f"{float(table['cap_tv'].iloc[0]):.4g} N; seeds {list(config.seeds)}"
    )
    for _, row in summary.iterrows():
        if row["status"] != "chosen":
            print(f"{row['controller']}: {row['status']}")
            continue
        print(
            f"{row['controller']}: seed {row['seed']} trial {row['trial']}, validation tail "
            f"RMS {row['validation_rms']:.3g} rad, TV(u) {row['validation_tv']:.4g} N; test "
            f"tail RMS {row['test_rms']:.3g} rad (over seeds {row['test_rms_min']:.3g}–"
            f"{row['test_rms_max']:.3g}), TV(u) {row['test_tv']:.4g} N; params {row['params']}"
        )
    print(
        f"wrote {Path(out) / 'pareto.parquet'}, {Path(out) / SUMMARY_FILE} and "
        f"{Path(out) / 'tuned.toml'}"
    )
    return 0


def _check_dimensions(config: TuneConfig) -> int:
    effects = [e for c in config.controllers for e in dimension_effects(config, c)]
    inert = [e for e in effects if e.change < INERT_TOLERANCE]
    for effect in effects:
        print(
            f"{effect.controller}.{effect.dimension} [{effect.low:g}, {effect.high:g}]: "
            f"tail RMS {effect.rms_low:.3g} → {effect.rms_high:.3g} rad, TV(u) "
            f"{effect.tv_low:.4g} → {effect.tv_high:.4g} N, change {effect.change:.2%} "
            + ("INERT" if effect in inert else "ok")
        )
    if inert:
        print(
            f"{len(inert)} inert dimension(s) (change < {INERT_TOLERANCE:.0%} of either "
            "training objective): drop or replace them"
        )
    return 1 if inert else 0
