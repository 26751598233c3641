"""The comparison study: configs, scenarios, simulator, metrics, store, runner, tuning, bench.

One sub-package per concern, each importing only those below it (tests/test_layering.py):
:mod:`study.config` (configs, schema, validation), :mod:`study.sim` (the simulator, its result,
metrics and series), :mod:`study.design` (a config expanded into runs), :mod:`study.store` (the
results folder, fingerprints, provenance), :mod:`study.run` (the runner, backends, one run's
execution), :mod:`study.tune` (equal-budget tuning) and :mod:`study.bench` (speed figures);
:mod:`study.errors` (how a command ends) and :mod:`study.progress` (progress on stderr) sit
below them all and :mod:`study.studies` (what a command runs) above. The commands are
:mod:`afsmc_study`'s.
"""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.reference import (
    EXCITING_REFERENCE,
    PAPER_REFERENCE,
    MultisineReference,
    Reference,
    SinusoidalReference,
)
from study.sim.result import SimulationResult
from study.sim.simulator import SimulationSettings, simulate

__all__ = [
    "EXCITING_REFERENCE",
    "PAPER_REFERENCE",
    "Disturbance",
    "MultisineReference",
    "Reference",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidalReference",
    "simulate",
]
