"""``afsmc-study bench``: speed figures of the study engine, side by side with python-control.

(a) wall time of one 20 s run at Ts = 1 ms per controller (median of several, after the
    first call has compiled or loaded the numba code);
(b) throughput of the scenario matrix (runs/s, metrics included) on a representative batch
    drawn from ``default.toml``, with every core;
(c) :func:`control.input_output_response` on the same AFSMC and LQR closed loops (through
    :func:`study.interop.closed_loop_response`) over a shorter horizon, both scaled per
    simulated second, and their ratio.

Figures, not a test: they depend on the machine and on what else runs on it.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import statistics
import time
from collections.abc import Callable
from typing import Any

from afsmc.controller import available_controllers, make_controller
from afsmc.plant import NOMINAL
from study.config import load_config
from study.errors import UsageError
from study.runner import default_jobs, run_specs
from study.scenarios import expand_runs
from study.simulator import SimulationSettings, simulate

__all__ = ["configure", "execute"]

_X0 = (0.2, 0.2, 0.0, 0.0)


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the ``bench`` arguments to ``parser``."""
    parser.add_argument("--repeats", type=int, default=5, metavar="N",
                        help="runs per controller for the median in (a) (default 5)")
    parser.add_argument("--batch", type=int, default=60, metavar="N",
                        help="runs of default.toml in the throughput batch (b) (default 60)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="processes for (b) (default: every CPU)")
    parser.add_argument("--pc-T", type=float, default=2.0, metavar="SECONDS",
                        help="simulated time of the python-control runs (c) (default 2 s)")


def _timed(function: Callable[[], Any]) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def _per_run(repeats: int) -> dict[str, float]:
    settings = SimulationSettings(T=20.0, Ts=1e-3)
    print(f"(a) one 20 s run at Ts = 1 ms (nominal plant, q(0) = (0.2, 0.2), no disturbance), "
          f"median of {repeats} after the first call")
    print(f"    {'controller':<14}{'first call (s)':>16}{'run (s)':>10}{'per sim. s (ms)':>17}")
    medians = {}
    for name in available_controllers():
        controller = make_controller(name)
        run = functools.partial(simulate, controller, NOMINAL, _X0, settings=settings)
        first = _timed(run)
        runs = [_timed(run) for _ in range(repeats)]
        medians[name] = statistics.median(runs)
        print(f"    {name:<14}{first:>16.3f}{medians[name]:>10.3f}"
              f"{1e3 * medians[name] / settings.T:>17.2f}")
    return medians


def _throughput(batch: int, jobs: int) -> None:
    specs = expand_runs(load_config("default"))
    step = max(1, len(specs) // batch)
    sample = specs[::step][:batch]
    start = time.perf_counter()
    run_specs(sample, lambda *_: None, jobs=jobs, progress=False)
    wall = time.perf_counter() - start
    rate = len(sample) / wall
    print(f"(b) matrix throughput: {len(sample)} runs of default.toml (every {step}th of "
          f"{len(specs)}: every controller, mixed scenarios, {specs[0].T:g} s each, metrics "
          f"included, nothing stored), {jobs} process(es): {rate:.2f} runs/s ({wall:.1f} s) "
          f"→ the full default study ≈ {len(specs) / rate:.0f} s")


def _python_control(T: float, ours: dict[str, float]) -> None:
    print(f"(c) python-control input_output_response on the same closed loops, T = {T:g} s "
          "(continuous controller, solve_ivp RK45), against this engine's 20 s run; "
          "both per simulated second")
    try:
        interop = importlib.import_module("study.interop")
        response = interop.closed_loop_response
    except (ModuleNotFoundError, AttributeError):
        print("    n/a (study.interop.closed_loop_response is not installed)")
        return
    print(f"    {'controller':<14}{'python-control (s/s)':>22}{'this engine (s/s)':>20}"
          f"{'ratio':>10}")
    for name in ("afsmc", "lqr"):
        if name not in ours:
            print(f"    {name:<14}{'n/a (not registered)':>22}")
            continue
        controller = make_controller(name)
        wall = _timed(functools.partial(response, controller, NOMINAL, _X0, T))
        theirs, mine = wall / T, ours[name] / 20.0
        print(f"    {name:<14}{theirs:>22.4f}{mine:>20.5f}{theirs / mine:>9.0f}×")


def execute(args: argparse.Namespace) -> int:
    """Print the three speed figures; return 0."""
    for name in ("repeats", "batch"):
        if getattr(args, name) < 1:
            raise UsageError(f"--{name}: got {getattr(args, name)}, expected an integer ≥ 1")
    if not args.pc_T > 0:
        raise UsageError(f"--pc-T: got {args.pc_T}, expected a duration > 0 s")
    jobs = args.jobs if args.jobs is not None else default_jobs()
    print(f"afsmc-study bench: {default_jobs()} CPU(s) available")
    ours = _per_run(args.repeats)
    _throughput(args.batch, jobs)
    _python_control(args.pc_T, ours)
    return 0
