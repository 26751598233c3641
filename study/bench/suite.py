"""``afsmc-study bench``: speed figures of the study engine, side by side with python-control.

(a) CPU time of one 20 s run at Ts = 1 ms per controller through
    :func:`study.sim.simulator.simulate` (after the first call has compiled or loaded the numba
    code), the median of several rounds; each round runs every controller and (b) once, one
    after the other, so that a slow spell of a shared machine slows them alike;
(b) the plain hand-written loop :func:`study.bench.loops.plain_afsmc` (the AFSMC's maths in one
    numba function), timed in the same rounds, and the engine's ratio to it (the median of
    the rounds' ratios);
(c) throughput of the scenario matrix (runs/s, metrics included) on a representative batch
    drawn from ``default.toml``, with every core;
(d) :func:`control.input_output_response` on the same sampled AFSMC and LQR closed loops
    (:mod:`study.bench.python_control`: discrete-time nlsys with dt = Ts) over a shorter
    horizon, both scaled per simulated second, and their ratio, in two versions: the law and
    the RK4 plant step written in numpy (:mod:`study.bench.numpy_loop`, as a python-control
    user writes them), and this project's compiled kernel and RK4 step inside python-control
    (python-control's orchestration alone, the same numbers as ``simulate`` bit for bit);
    each checked against ``simulate``;
(d') for reference only, python-control's *continuous* loop (:func:`study.sim.interop.
    closed_loop_response`: no sampling or hold, solve_ivp RK45), a different and much
    cheaper problem for a switching controller (the integrator takes long steps);
(e) the per-run overhead besides the simulation at many short runs (default 10,000), and the
    files the folder holds (:mod:`study.bench.overhead`);
(parts, with ``--parts``) the per-part breakdown of one AFSMC sample (:mod:`study.bench.parts`).

Figures, not a test: they depend on the machine and on what else runs on it. (a), (b) and (d)
are CPU seconds of this process, which other processes on a shared machine inflate far less
than wall time (the AFSMC's wall time is printed too); (c) is wall time over every process.
:func:`print_bench` prints them all; the command is :mod:`afsmc_study.bench`.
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

from afsmc.controller import Controller
from afsmc.plant import NOMINAL
from afsmc.plants.registry import available_plants, get_plant
from afsmc.registry import available_controllers, make_controller
from afsmc.signals.reference import PAPER_REFERENCE
from study.bench.loops import plain_afsmc
from study.bench.overhead import print_overhead
from study.bench.parts import print_parts
from study.bench.python_control import sampled_closed_loop_response
from study.config.study_config import load_config
from study.design.scenarios import expand_runs
from study.run.runner import default_jobs, run_specs
from study.sim.interop import closed_loop_response
from study.sim.simulator import SimulationSettings, simulate

__all__ = ["AFSMC_TARGET", "OTHERS_TARGET", "print_bench"]

_X0 = (0.2, 0.2, 0.0, 0.0)
_PLAIN = "(plain loop)"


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


AFSMC_TARGET = 0.025
"""Issue 24's target for the AFSMC's 20 s run, CPU seconds."""
OTHERS_TARGET = 0.01
"""Issue 24's target for every other built-in controller's 20 s run, CPU seconds."""


def _run_on_its_plant(controller: Controller, settings: SimulationSettings) -> Callable[[], Any]:
    """One 20 s run of ``controller`` on the nominal plant of its family.

    The pendulum's controllers run from q(0) = (0.2, 0.2) on the paper's model; a
    controller of another family (the arm's) on that family's first registered plant, from
    that plant's own initial state and reference.
    """
    family = controller.tags().plant_family
    if family in (None, "pendulum"):
        return functools.partial(simulate, controller, NOMINAL, _X0, settings=settings)
    plant = next(get_plant(name) for name in available_plants() if get_plant(name).family == family)
    return functools.partial(simulate, controller, settings=settings, plant_model=plant.name)


def _print_targets(medians: dict[str, float]) -> None:
    """The issue's targets beside the medians of (a): met or missed, by how much."""
    lines = []
    for name, seconds in medians.items():
        target = AFSMC_TARGET if name == "afsmc" else OTHERS_TARGET
        verdict = "meets" if seconds <= target else f"misses by {seconds / target:.2f}×"
        lines.append(f"{name} {seconds:.4f} s {verdict}")
    print(
        f"    targets: afsmc ≤ {AFSMC_TARGET} s, every other ≤ {OTHERS_TARGET} s: "
        + "; ".join(lines)
    )


def _per_run(repeats: int) -> tuple[dict[str, float], float]:
    """(a) and (b): every controller and the plain loop timed side by side, in rounds.

    Each round runs every controller once and the plain loop once, one after the other, so a
    slow spell on a shared machine slows all of them alike; the median is over the rounds,
    and the AFSMC's ratio to the plain loop is the median of the per-round ratios.
    """
    settings = SimulationSettings(T=20.0, Ts=1e-3)
    print(
        f"(a) one 20 s run at Ts = 1 ms (nominal plant, q(0) = (0.2, 0.2), no disturbance), "
        f"median of {repeats} rounds after the first call; each round runs every controller "
        "and the plain loop (b) once, side by side"
    )
    runs: dict[str, Callable[[], Any]] = {
        name: _run_on_its_plant(make_controller(name), settings) for name in available_controllers()
    }
    afsmc = make_controller("afsmc")
    runs[_PLAIN] = functools.partial(
        plain_afsmc,
        afsmc.parameters(),
        NOMINAL.as_array(),
        np.array(_X0),
        PAPER_REFERENCE.as_array(),
        settings.Ts,
        settings.n_steps,
    )
    first = {name: _timed(run) for name, run in runs.items()}
    cpu: dict[str, list[float]] = {name: [] for name in runs}
    wall: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            cpu[name].append(_timed(run))
            wall[name].append(_wall(run))
    print(
        f"    {'controller':<22}{'first call (s)':>16}{'simulate (s)':>14}{'(range)':>18}"
        f"{'(wall)':>9}{'per sim. s (ms)':>17}"
    )
    medians = {name: statistics.median(times) for name, times in cpu.items()}
    for name in runs:
        if name == _PLAIN:
            continue
        low, high = min(cpu[name]), max(cpu[name])
        print(
            f"    {name:<22}{first[name]:>16.3f}{medians[name]:>14.4f}"
            f"{f'{low:.4f}–{high:.4f}':>18}{statistics.median(wall[name]):>9.4f}"
            f"{1e3 * medians[name] / settings.T:>17.2f}"
        )
    plain = medians.pop(_PLAIN)
    _print_targets(medians)
    print(
        f"(b) plain loop (study.bench.loops.plain_afsmc: the AFSMC's maths, 625 rules, RK4, "
        f"ZOH, adaptation with projection, in one numba function): {plain:.4f} s per 20 s run "
        f"(range {min(cpu[_PLAIN]):.4f}–{max(cpu[_PLAIN]):.4f})"
    )
    if "afsmc" in medians:
        ratios = [a / b for a, b in zip(cpu["afsmc"], cpu[_PLAIN], strict=True)]
        print(
            f"    afsmc through simulate / plain loop = {statistics.median(ratios):.2f}× "
            f"(median of the rounds' ratios; range {min(ratios):.2f}–{max(ratios):.2f})"
        )
    return medians, plain


def _throughput(batch: int, jobs: int) -> None:
    specs = expand_runs(load_config("default"))
    step = max(1, len(specs) // batch)
    sample = specs[::step][:batch]
    # not timed: the workers' first runs load the compiled loop for each disturbance kind and
    # tabulate the noise disturbance (once per process), a cost of the pool, not of a run
    run_specs(
        specs[:: max(1, len(specs) // (4 * jobs))], lambda *_: None, jobs=jobs, progress=False
    )
    start = time.perf_counter()
    run_specs(sample, lambda *_: None, jobs=jobs, progress=False)
    wall = time.perf_counter() - start
    rate = len(sample) / wall
    print(
        f"(c) matrix throughput: {len(sample)} runs of default.toml (every {step}th of "
        f"{len(specs)}: every controller, mixed scenarios, {specs[0].T:g} s each, metrics "
        f"included, nothing stored), {jobs} process(es), after a warm-up batch: {rate:.1f} "
        f"runs/s ({wall:.1f} s wall) "
        f"→ the full default study ≈ {len(specs) / rate:.0f} s"
    )


def _python_control_sampled(T: float, ours: dict[str, float], plain: float) -> None:
    print(
        f"(d) python-control on the same sampled closed loop (study.bench.python_control: "
        f"reference, controller and RK4-discretised plant as discrete-time nlsys, dt = Ts = "
        f"1 ms, interconnect + input_output_response), T = {T:g} s, against this engine's 20 s "
        "run; both per simulated second. Two versions of the controller's law and the plant "
        "step:"
    )
    print(
        "    numpy: both written in numpy (study.bench.numpy_loop), as a python-control user "
        "writes them;"
    )
    print(
        "    compiled: this project's compiled kernel and RK4 step inside python-control (its "
        "orchestration alone: the hardest case for this engine)"
    )
    print(
        f"    {'controller':<14}{'version':<10}{'python-control (s/s)':>22}"
        f"{'this engine (s/s)':>20}{'ratio':>10}{'max |Δq|, |Δu| vs simulate':>30}"
    )
    settings = SimulationSettings(T=T, Ts=1e-3)
    for name in ("afsmc", "lqr"):
        if name not in ours:
            print(f"    {name:<14}{'n/a (not registered)':>22}")
            continue
        controller = make_controller(name)
        reference = simulate(controller, NOMINAL, _X0, settings=settings)
        mine = ours[name] / 20.0
        for version, numpy in (("numpy", True), ("compiled", False)):
            sampled_closed_loop_response(controller, _X0, 2e-3, 1e-3, numpy=numpy)  # warm-up
            start = time.process_time()
            response = sampled_closed_loop_response(controller, _X0, T, 1e-3, numpy=numpy)
            theirs = (time.process_time() - start) / T
            dq = float(np.max(np.abs(response.outputs[0:4].T - reference.states)))
            du = float(np.max(np.abs(response.outputs[4:6].T - reference.inputs)))
            print(
                f"    {name:<14}{version:<10}{theirs:>22.4f}{mine:>20.5f}{theirs / mine:>9.0f}×"
                f"{dq:>18.1e}, {du:.1e}"
            )
            if name == "afsmc":
                print(
                    f"    {'(plain loop)':<24}{'':>22}{plain / 20.0:>20.5f}"
                    f"{theirs / (plain / 20.0):>9.0f}×"
                )


def _python_control_continuous(T: float, ours: dict[str, float]) -> None:
    print(
        f"(d') for reference, not the same loop: python-control's continuous closed loop "
        f"(study.sim.interop.closed_loop_response: the controller evaluated continuously, no hold, "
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
    batch: int = 300,
    jobs: int | None = None,
    pc_T: float = 1.0,
    pc_continuous_T: float = 2.0,
    *,
    parts: bool = False,
    overhead_runs: int = 10_000,
) -> None:
    """Print the speed figures (a)–(e) of the module docstring, and with ``parts`` the breakdown.

    Parameters
    ----------
    repeats : int
        Runs per controller for the medians of (a) and (b).
    batch : int
        Runs of ``default.toml`` in the throughput batch (c).
    jobs : int, optional
        Processes for (c) (default: every CPU, :func:`study.run.runner.default_jobs`).
    pc_T : float
        Simulated time of the python-control runs of the sampled closed loop (d), s.
    pc_continuous_T : float
        Simulated time of the continuous python-control runs (d'), s.
    parts : bool
        Also print where one AFSMC sample spends its time (:mod:`study.bench.parts`).
    overhead_runs : int
        The least number of short runs of the per-run overhead (e).
    """
    jobs = jobs if jobs is not None else default_jobs()
    print(
        f"afsmc-study bench: {default_jobs()} CPU(s) available, load average "
        f"{os.getloadavg()[0]:.1f}; times are CPU seconds of this process (median)"
    )
    # one BLAS thread: an idle OpenBLAS thread spins after a call (a controller's Riccati solve)
    # and its spinning would count as this process's CPU time in the simulations' figures
    with threadpool_limits(limits=1):
        ours, plain = _per_run(repeats)
        _throughput(batch, jobs)
        _python_control_sampled(pc_T, ours, plain)
        _python_control_continuous(pc_continuous_T, ours)
        print_overhead(overhead_runs)
        if parts:
            print_parts()
