"""``afsmc-study bench``: speed figures of the study engine, side by side with python-control.

(a) wall time of one 20 s run at Ts = 1 ms per controller (median of several, after the
    first call has compiled or loaded the numba code), through :func:`study.simulator.simulate`;
(b) the plain hand-written loop :func:`study.bench_loops.plain_afsmc` (the AFSMC's maths in one
    numba function) and the engine's ratio to it;
(c) throughput of the scenario matrix (runs/s, metrics included) on a representative batch
    drawn from ``default.toml``, with every core;
(d) :func:`control.input_output_response` on the same sampled AFSMC and LQR closed loops
    (:mod:`study.bench_python_control`: discrete-time nlsys with dt = Ts, the plant stepped by
    the simulator's RK4, so the same numbers as ``simulate``, which it checks) over a shorter
    horizon, both scaled per simulated second, and their ratio;
(d') for reference only, python-control's *continuous* loop (:func:`study.interop.
    closed_loop_response`: no sampling or hold, solve_ivp RK45), a different and much
    cheaper problem for a switching controller (the integrator takes long steps);
(parts, with ``--parts``) the per-part breakdown of one AFSMC sample (:mod:`study.bench_parts`).

Figures, not a test: they depend on the machine and on what else runs on it. (a), (b) and (d)
are CPU seconds of this process, which other processes on a shared machine inflate far less
than wall time (the AFSMC's wall time is printed too); (c) is wall time over every process.
:func:`print_bench` prints them all; the command is :mod:`cli.bench`.
"""

from __future__ import annotations

import functools
import os
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from afsmc.plant import NOMINAL
from afsmc.registry import available_controllers, make_controller
from study.bench_loops import plain_afsmc
from study.bench_parts import print_parts
from study.bench_python_control import sampled_closed_loop_response
from study.config import load_config
from study.interop import closed_loop_response
from study.reference import PAPER_REFERENCE
from study.runner import default_jobs, run_specs
from study.scenarios import expand_runs
from study.simulator import SimulationSettings, simulate

__all__ = ["print_bench"]

_X0 = (0.2, 0.2, 0.0, 0.0)


def _timed(function: Callable[[], Any]) -> float:
    """CPU time of one call (this process): on a shared machine, unlike wall time, it does not
    count the time other processes hold the core. Every figure below is CPU time; the wall
    time of the AFSMC run is printed beside it."""
    start = time.process_time()
    function()
    return time.process_time() - start


def _wall(function: Callable[[], Any]) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def _per_run(repeats: int) -> dict[str, float]:
    settings = SimulationSettings(T=20.0, Ts=1e-3)
    print(
        f"(a) one 20 s run at Ts = 1 ms (nominal plant, q(0) = (0.2, 0.2), no disturbance), "
        f"median of {repeats} after the first call"
    )
    print(
        f"    {'controller':<22}{'first call (s)':>16}{'simulate (s)':>14}{'(wall)':>9}"
        f"{'per sim. s (ms)':>17}"
    )
    medians = {}
    for name in available_controllers():
        controller = make_controller(name)
        run = functools.partial(simulate, controller, NOMINAL, _X0, settings=settings)
        first = _timed(run)
        medians[name] = statistics.median(_timed(run) for _ in range(repeats))
        walls = statistics.median(_wall(run) for _ in range(repeats))
        print(
            f"    {name:<22}{first:>16.3f}{medians[name]:>14.4f}{walls:>9.4f}"
            f"{1e3 * medians[name] / settings.T:>17.2f}"
        )
    return medians


def _plain(repeats: int, ours: dict[str, float]) -> float:
    controller = make_controller("afsmc")
    settings = SimulationSettings(T=20.0, Ts=1e-3)
    run = functools.partial(
        plain_afsmc,
        controller.parameters(),
        NOMINAL.as_array(),
        np.array(_X0),
        PAPER_REFERENCE.as_array(),
        settings.Ts,
        settings.n_steps,
    )
    _timed(run)
    plain = statistics.median(_timed(run) for _ in range(repeats))
    print(
        f"(b) plain loop (study.bench_loops.plain_afsmc: the AFSMC's maths, 625 rules, RK4, "
        f"ZOH, adaptation with projection, in one numba function): {plain:.4f} s per 20 s run"
    )
    if "afsmc" in ours:
        print(f"    afsmc through simulate / plain loop = {ours['afsmc'] / plain:.2f}×")
    return plain


def _throughput(batch: int, jobs: int) -> None:
    specs = expand_runs(load_config("default"))
    step = max(1, len(specs) // batch)
    sample = specs[::step][:batch]
    start = time.perf_counter()
    run_specs(sample, lambda *_: None, jobs=jobs, progress=False)
    wall = time.perf_counter() - start
    rate = len(sample) / wall
    print(
        f"(c) matrix throughput: {len(sample)} runs of default.toml (every {step}th of "
        f"{len(specs)}: every controller, mixed scenarios, {specs[0].T:g} s each, metrics "
        f"included, nothing stored), {jobs} process(es): {rate:.2f} runs/s ({wall:.1f} s wall) "
        f"→ the full default study ≈ {len(specs) / rate:.0f} s"
    )


def _python_control_sampled(T: float, ours: dict[str, float], plain: float) -> None:
    print(
        f"(d) python-control on the same sampled closed loop (study.bench_python_control: "
        f"controller and RK4-discretised plant as discrete-time nlsys, dt = Ts = 1 ms, "
        f"interconnect + input_output_response), T = {T:g} s, against this engine's 20 s run; "
        "both per simulated second"
    )
    print(
        f"    {'controller':<14}{'python-control (s/s)':>22}{'this engine (s/s)':>20}"
        f"{'ratio':>10}{'max |Δq|, |Δu| vs simulate':>30}"
    )
    settings = SimulationSettings(T=T, Ts=1e-3)
    for name in ("afsmc", "lqr"):
        if name not in ours:
            print(f"    {name:<14}{'n/a (not registered)':>22}")
            continue
        controller = make_controller(name)
        sampled_closed_loop_response(controller, _X0, 2e-3, 1e-3)  # compiles what it calls
        start = time.process_time()
        response = sampled_closed_loop_response(controller, _X0, T, 1e-3)
        wall = time.process_time() - start
        outputs = response.outputs
        reference = simulate(controller, NOMINAL, _X0, settings=settings)
        dq = float(np.max(np.abs(outputs[0:4].T - reference.states)))
        du = float(np.max(np.abs(outputs[4:6].T - reference.inputs)))
        theirs, mine = wall / T, ours[name] / 20.0
        print(
            f"    {name:<14}{theirs:>22.4f}{mine:>20.5f}{theirs / mine:>9.0f}×{dq:>18.1e}, {du:.1e}"
        )
        if name == "afsmc":
            print(
                f"    {'(plain loop)':<14}{'':>22}{plain / 20.0:>20.5f}"
                f"{theirs / (plain / 20.0):>9.0f}×"
            )


def _python_control_continuous(T: float, ours: dict[str, float]) -> None:
    print(
        f"(d') for reference, not the same loop: python-control's continuous closed loop "
        f"(study.interop.closed_loop_response: the controller evaluated continuously, no hold, "
        f"solve_ivp RK45 rtol 1e-6), T = {T:g} s, per simulated second"
    )
    for name in ("afsmc", "lqr"):
        if name not in ours:
            continue
        controller = make_controller(name)
        wall = _timed(functools.partial(closed_loop_response, controller, NOMINAL, _X0, T))
        theirs, mine = wall / T, ours[name] / 20.0
        print(f"    {name:<14}{theirs:>22.4f}{mine:>20.5f}{theirs / mine:>9.0f}×")


def print_bench(
    repeats: int = 5,
    batch: int = 60,
    jobs: int | None = None,
    pc_T: float = 1.0,
    pc_continuous_T: float = 2.0,
    *,
    parts: bool = False,
) -> None:
    """Print the speed figures (a)–(d) of the module docstring, and with ``parts`` the breakdown.

    Parameters
    ----------
    repeats : int
        Runs per controller for the medians of (a) and (b).
    batch : int
        Runs of ``default.toml`` in the throughput batch (c).
    jobs : int, optional
        Processes for (c) (default: every CPU, :func:`study.runner.default_jobs`).
    pc_T : float
        Simulated time of the python-control runs of the sampled closed loop (d), s.
    pc_continuous_T : float
        Simulated time of the continuous python-control runs (d'), s.
    parts : bool
        Also print where one AFSMC sample spends its time (:mod:`study.bench_parts`).
    """
    jobs = jobs if jobs is not None else default_jobs()
    print(
        f"afsmc-study bench: {default_jobs()} CPU(s) available, load average "
        f"{os.getloadavg()[0]:.1f}; times are CPU seconds of this process (median)"
    )
    # one BLAS thread: an idle OpenBLAS thread spins after a call (a controller's Riccati solve)
    # and its spinning would count as this process's CPU time in the simulations' figures
    with threadpool_limits(limits=1):
        ours = _per_run(repeats)
        plain = _plain(repeats, ours)
        _throughput(batch, jobs)
        _python_control_sampled(pc_T, ours, plain)
        _python_control_continuous(pc_continuous_T, ours)
        if parts:
            print_parts()
