"""(e) of ``afsmc-study bench``: what a stored run costs besides its simulation.

A study of many short runs (default 10,000 runs of 10 samples of ``smc`` on the paper's
pendulum: the simulation is a small part of each) is timed three ways, one process, CPU time
(:func:`time.process_time`, user and system: the store's cost is mostly system calls, and a
shared machine's load does not enter it as it enters wall time):

* **simulation**: each run's controller built (once, as the runner caches it) and simulated,
  :func:`study.run.execution.simulate_spec`, nothing else;
* **executed**: :func:`study.run.execution.execute_stored`, as a worker runs it: the simulation,
  the metrics and the time series encoded as its file's bytes;
* **stored**: :func:`study.run.runner.run_study` into a fresh folder: the above, fingerprints,
  the rows chunks and series packs written (:mod:`study.store.chunks`), the consolidated table,
  the series index and the manifest.

The per-run overhead is (stored − simulation) / runs; its two parts, the worker's
(executed − simulation) and the store's (stored − executed), are printed beside it, with the
number of files the folder holds.

A shared machine's speed drifts within seconds, and each part is a difference of two timings,
so the timings are taken side by side: the simulation and the execution of each run one after
the other (in alternating order), accumulated apart; and that pass again after the stored
study, so that the two passes bracket it and their mean is compared with it. The spread of the
two passes is printed, as the figures' uncertainty.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from study.config.study_config import StudyConfig, parse_config
from study.design.scenarios import expand_runs
from study.run.execution import build_controller, execute_stored, simulate_spec
from study.run.runner import run_study

__all__ = ["OverheadFigures", "measure_overhead", "overhead_config", "print_overhead"]


def overhead_config(runs: int) -> StudyConfig:
    """A study of at least ``runs`` short runs (10 samples each), all distinct scenarios.

    Parameters
    ----------
    runs : int
        The least number of runs (≥ 1); the grid is k pendulum masses × m initial angles with
        k = ⌈√runs⌉, m = ⌈runs / k⌉.

    Returns
    -------
    StudyConfig

    Raises
    ------
    ValueError
        If ``runs`` < 1.
    """
    if runs < 1:
        raise ValueError(f"runs: got {runs}, expected an integer ≥ 1")
    k = math.isqrt(runs - 1) + 1
    m = -(-runs // k)
    masses = ", ".join(f"{0.5 + 1.5 * i / k:.6f}" for i in range(k))
    angles = ", ".join(f"[{0.5 * j / m:.6f}, {-0.5 * j / m:.6f}]" for j in range(m))
    text = (
        '[study]\nname = "bench-overhead"\nseed = 1\n'
        '[[controllers]]\nname = "smc"\n'
        "[simulation]\nT = 0.01\nTs = 0.001\n"
        f"[axes]\nmass = {{ m1 = [{masses}] }}\ninitial_angles = [{angles}]\n"
    )
    return parse_config(text, file="bench-overhead.toml")


@dataclass(frozen=True)
class OverheadFigures:
    """CPU seconds of the three timings of the module docstring, and what they cover.

    Attributes
    ----------
    runs : int
        Runs of the study.
    simulation : float
        CPU seconds of every run's simulation (the mean of the two passes).
    executed : float
        CPU seconds of every run executed as a worker runs it (the mean of the two passes).
    stored : float
        CPU seconds of :func:`study.run.runner.run_study` into a fresh folder.
    files : int
        Files the results folder holds.
    executed_passes : tuple of (float, float)
        The two passes' execution times, CPU seconds (default ``(0.0, 0.0)``).
    """

    runs: int
    simulation: float
    executed: float
    stored: float
    files: int
    executed_passes: tuple[float, float] = (0.0, 0.0)
    """The two passes' execution times whose mean is :attr:`executed` (before, after)."""

    def per_run_ms(self, seconds: float) -> float:
        """``seconds`` per run, in ms."""
        return 1e3 * seconds / self.runs


def measure_overhead(runs: int = 10_000) -> OverheadFigures:
    """Time :func:`overhead_config`'s study three ways (module docstring).

    Parameters
    ----------
    runs : int
        The least number of runs (the grid may hold a few more).

    Returns
    -------
    OverheadFigures
    """
    config = overhead_config(runs)
    specs = expand_runs(config)
    for spec in specs[:20]:  # not timed: the compiled loop loaded, the controller built
        execute_stored(spec)
    clock = time.process_time  # jobs=1: every run is computed in this process

    def side_by_side() -> tuple[float, float]:
        """CPU seconds of every run simulated and executed, one after the other per run."""
        simulated = executed = 0.0
        for i, spec in enumerate(specs):
            for task in (0, 1) if i % 2 == 0 else (1, 0):
                start = clock()
                if task == 0:
                    simulate_spec(
                        build_controller(spec.controller.name, spec.controller.params), spec
                    )
                    simulated += clock() - start
                else:
                    execute_stored(spec)
                    executed += clock() - start
        return simulated, executed

    simulation_before, executed_before = side_by_side()
    with tempfile.TemporaryDirectory(prefix="afsmc-bench-") as folder:
        out = Path(folder) / "study"
        start = clock()
        run_study(config, out, jobs=1, progress=False, note=lambda _: None)
        stored = clock() - start
        files = sum(1 for path in out.rglob("*") if path.is_file())
    simulation_after, executed_after = side_by_side()
    return OverheadFigures(
        len(specs),
        (simulation_before + simulation_after) / 2,
        (executed_before + executed_after) / 2,
        stored,
        files,
        (executed_before, executed_after),
    )


def print_overhead(runs: int = 10_000) -> OverheadFigures:
    """Measure (:func:`measure_overhead`) and print figure (e); returns the figures.

    Parameters
    ----------
    runs : int, optional
        The least number of runs (default 10,000; the grid may hold a few more).

    Returns
    -------
    OverheadFigures
        The figures printed.
    """
    f = measure_overhead(runs)
    print(
        f"(e) per-run overhead at {f.runs:,} short runs (smc, 10 samples each, one process, "
        f"CPU): simulation {f.per_run_ms(f.simulation):.3f} ms/run; executed as a worker "
        f"(+ metrics, series encoded) {f.per_run_ms(f.executed):.3f} ms/run; stored by "
        f"run_study {f.per_run_ms(f.stored):.3f} ms/run → overhead besides the simulation "
        f"{f.per_run_ms(f.stored - f.simulation):.3f} ms/run (worker "
        f"{f.per_run_ms(f.executed - f.simulation):.3f}, store "
        f"{f.per_run_ms(f.stored - f.executed):.3f}); the folder holds {f.files:,} files; "
        f"the two execution passes around the stored study: "
        f"{f.per_run_ms(f.executed_passes[0]):.3f} and "
        f"{f.per_run_ms(f.executed_passes[1]):.3f} ms/run"
    )
    return f
