"""The comparison study: configs, scenarios, simulator, metrics, runner (commands: :mod:`cli`)."""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from study.disturbances import Disturbance
from study.reference import PAPER_REFERENCE, SinusoidalReference
from study.result import SimulationResult
from study.simulator import SimulationSettings, simulate

__all__ = [
    "PAPER_REFERENCE",
    "Disturbance",
    "SimulationResult",
    "SimulationSettings",
    "SinusoidalReference",
    "simulate",
]
