"""``afsmc-study paper [--out DIR] [--T SECONDS] [--Ts SECONDS] [--controllers NAMES]``.

The paper's §6 case for every registered controller (:func:`study.run.paper.run_paper_case`), its
metrics, time series and manifest (:func:`study.run.paper.write_paper_data`) and Fig. 4–7
(:func:`reports.assemble.paper_figures.write_paper_figures`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from afsmc.registry import available_controllers
from reports.assemble.paper_figures import write_paper_figures
from study.errors import UsageError
from study.run.paper import SUMMARY_COLUMNS, run_paper_case, write_paper_data
from study.sim.simulator import SimulationSettings

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``afsmc-study paper``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of the ``paper`` sub-command, to which the arguments are added.
    """
    parser.add_argument("--out", default="results/paper", help="output folder (results/paper)")
    parser.add_argument("--T", type=float, default=20.0, help="duration, s (20)")
    parser.add_argument("--Ts", type=float, default=1e-3, help="sample period, s (0.001)")
    parser.add_argument(
        "--controllers",
        default=None,
        help="comma-separated registered names (default: all registered controllers)",
    )


def _checked(args: argparse.Namespace) -> list[str] | None:
    """The controller names of ``--controllers`` (None: all), after checking every argument.

    Raises
    ------
    UsageError
        If ``--T`` or ``--Ts`` is not a valid duration or sample period, or a name is not a
        registered controller.
    """
    try:
        SimulationSettings(T=args.T, Ts=args.Ts)
    except ValueError as exc:
        raise UsageError(f"--T, --Ts: {exc}") from None
    if not args.controllers:
        return None
    names = args.controllers.split(",")
    known = available_controllers()
    for name in names:
        if name not in known:
            raise UsageError(
                f"--controllers: got {name!r}, expected comma-separated registered controllers "
                f"(one of {', '.join(known)})"
            )
    return names


def execute(args: argparse.Namespace) -> int:
    """Run §6, write Fig. 4–7 (PNG, SVG), metrics.csv, timeseries.parquet, manifest.json.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments parsed by the parser :func:`configure` set up.

    Returns
    -------
    int
        The exit code, 0 (a controller's failed run is printed, not an error; a bad
        argument raises :class:`~study.errors.UsageError`).
    """
    names = _checked(args)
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
