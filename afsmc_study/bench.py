"""``afsmc-study bench [--repeats N] [--batch N] [--jobs N] [--pc-T SECONDS]
[--pc-continuous-T SECONDS] [--overhead-runs N] [--parts]``.

Speed figures of the study engine, side by side with python-control, printed by
:func:`study.bench.suite.print_bench` (each figure is described in :mod:`study.bench.suite`).
"""

from __future__ import annotations

import argparse

from study.bench.suite import print_bench
from study.errors import UsageError

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``bench`` arguments to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``bench`` sub-command, to which the arguments are added.
    """
    parser.add_argument(
        "--repeats",
        type=int,
        default=5,
        metavar="N",
        help="rounds for the medians of (a) and (b) (default 5)",
    )
    parser.add_argument(
        "--batch",
        type=int,
        default=300,
        metavar="N",
        help="runs of default.toml in the throughput batch (c) (default 300)",
    )
    parser.add_argument(
        "--jobs", type=int, default=None, metavar="N", help="processes for (c) (default: every CPU)"
    )
    parser.add_argument(
        "--pc-T",
        type=float,
        default=1.0,
        metavar="SECONDS",
        help="simulated time of the python-control runs of the sampled loop (d) (default 1 s)",
    )
    parser.add_argument(
        "--pc-continuous-T",
        type=float,
        default=2.0,
        metavar="SECONDS",
        help="simulated time of the continuous python-control runs (d') (default 2 s)",
    )
    parser.add_argument(
        "--overhead-runs",
        type=int,
        default=10_000,
        metavar="N",
        help="short runs of the per-run overhead (e) (default 10,000; at most 50,000)",
    )
    parser.add_argument(
        "--parts", action="store_true", help="also print where one AFSMC sample spends its time"
    )


def execute(args: argparse.Namespace) -> int:
    """Check the arguments, print the speed figures; 0.

    The figures are :func:`study.bench.suite.print_bench`'s, each described in
    :mod:`study.bench.suite` (with ``--parts``, the per-part breakdown too).

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code, 0 (a bad argument raises :class:`~study.errors.UsageError` instead).
    """
    for name in ("repeats", "batch", "jobs", "overhead_runs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            option = name.replace("_", "-")
            raise UsageError(f"--{option}: got {value}, expected an integer ≥ 1")
    if args.overhead_runs > 50_000:
        raise UsageError(
            f"--overhead-runs: got {args.overhead_runs}, expected at most 50,000 (a study's limit)"
        )
    for option, value in (("--pc-T", args.pc_T), ("--pc-continuous-T", args.pc_continuous_T)):
        if not value > 0:
            raise UsageError(f"{option}: got {value}, expected a duration > 0 s")
    print_bench(
        args.repeats,
        args.batch,
        args.jobs,
        args.pc_T,
        args.pc_continuous_T,
        parts=args.parts,
        overhead_runs=args.overhead_runs,
    )
    return 0
