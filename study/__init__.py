"""The comparison study: configs, scenarios, simulator, metrics, runner (commands: :mod:`cli`)."""

import afsmc._numba_cache  # noqa: F401  (first: sets numba's cache folder)
from study.disturbances import Disturbance
from study.reference import (
    EXCITING_REFERENCE,
    PAPER_REFERENCE,
    MultisineReference,
    Reference,
    SinusoidalReference,
)
from study.result import SimulationResult
from study.simulator import SimulationSettings, simulate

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
