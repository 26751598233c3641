"""Monte Carlo scenarios: seeded Latin-hypercube draws over declared ranges (``[sampling]``).

A ``[sampling]`` table of a study config draws ``n`` scenarios with
:class:`scipy.stats.qmc.LatinHypercube` (seeded: the same ``seed`` gives the same draws, bit
for bit) over these dimensions, each a declared range ``[low, high]`` (equal ends fix it)::

    [sampling]
    n = 48                          # draws
    seed = 11                       # seeds the Latin hypercube
    m0 = [0.8, 1.2]                 # carriage-mass factor
    m1 = [0.5, 2.0]                 # pendulum-mass factor
    l = [0.8, 1.2]                  # length factor
    amplitude = [0.0, 0.3]          # sinusoidal torque disturbance, N·m (same on q1 and q2)
    frequency = [0.1, 2.0]          # its frequency, Hz
    phase = [0.0, 6.283185307179586]  # its phase, rad
    q1_0 = [-0.5, 0.5]              # initial angles, rad
    q2_0 = [-0.5, 0.5]

Dimensions left out keep their declared default (the nominal plant, no disturbance, the
paper's initial angles); every key's type, bounds and default is declared once, in
:data:`study.config.declarations.SAMPLING`. Each draw becomes an explicit scenario
(``study.config.axes.ExplicitScenario``) labelled ``mc-0000``, ``mc-0001``, … run by every
controller, so the scenario expansion and the run ids need nothing new.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import qmc

from study.config.axes import (
    DisturbanceEntry,
    ExplicitScenario,
    MassEntry,
    NoiseEntry,
)
from study.config.declarations import SAMPLING, SCENARIO, declared, sampling_ranges
from study.config.keys import NumberKey
from study.config.validation import Where, check_table

__all__ = [
    "DIMENSIONS",
    "FIXED",
    "SAMPLING_KEYS",
    "SamplingConfig",
    "parse_sampling",
    "sampled_scenarios",
]

DIMENSIONS: dict[str, tuple[str, float, float]] = {
    name: (key.described, float(key.minimum or 0.0), float(key.maximum or 0.0))
    for name, key in sampling_ranges().items()
}
"""Sampled dimension → (meaning, smallest and largest allowed value), as declared."""

FIXED = {name: float(key.default) for name, key in sampling_ranges().items()}
"""Value of a dimension that the ``[sampling]`` table does not name, as declared."""

SAMPLING_KEYS = tuple(SAMPLING)
"""The keys a ``[sampling]`` table accepts."""

LABEL = "mc-{:04d}"


@dataclass(frozen=True)
class SamplingConfig:
    """A validated ``[sampling]`` table: draws, seed, and the range of every dimension.

    Attributes
    ----------
    n : int
        Number of draws.
    seed : int
        Seed of the Latin hypercube.
    ranges : tuple of (str, float, float)
        ``(name, low, high)`` of each dimension the table names, in :data:`DIMENSIONS`
        order (equal ends fix it); a dimension not named keeps its :data:`FIXED` value.
    """

    n: int
    seed: int
    ranges: tuple[tuple[str, float, float], ...]

    def draws(self) -> np.ndarray:
        """The (n, 8) array of draws, columns in :data:`DIMENSIONS` order (seeded LHS)."""
        dimensions = sampling_ranges()
        order = list(dimensions)
        sampled = [(k, lo, hi) for k, lo, hi in self.ranges if hi > lo]
        values = np.tile([float(key.default) for key in dimensions.values()], (self.n, 1))
        for k, lo, _ in self.ranges:
            values[:, order.index(k)] = lo
        if sampled:
            unit = qmc.LatinHypercube(d=len(sampled), seed=np.random.default_rng(self.seed))
            scaled = qmc.scale(
                unit.random(self.n), [lo for _, lo, _ in sampled], [hi for _, _, hi in sampled]
            )
            for j, (k, _, _) in enumerate(sampled):
                values[:, order.index(k)] = scaled[:, j]
        return values


def parse_sampling(where: Where, value: Any) -> SamplingConfig:
    """Validate a ``[sampling]`` table.

    Parameters
    ----------
    where : Where
        Location for error messages (file and ``sampling``).
    value : Any
        The parsed TOML table.

    Returns
    -------
    SamplingConfig

    Raises
    ------
    ConfigError
        On an unknown key, a missing ``n``, a range that is not ``[low, high]`` with
        low ≤ high inside the dimension's allowed interval.
    """
    table = check_table(where, value, tuple(SAMPLING), required=("n",))
    n = declared(SAMPLING, "n", NumberKey).parse(where, table)
    seed = declared(SAMPLING, "seed", NumberKey).parse(where, table)
    ranges = []
    for name, key in sampling_ranges().items():
        bounds = key.parse(where, table)
        if bounds is not None:
            ranges.append((name, *bounds))
    return SamplingConfig(n=n, seed=seed, ranges=tuple(ranges))


def sampled_scenarios(sampling: SamplingConfig, Ts: float) -> tuple[ExplicitScenario, ...]:
    """The draws of ``sampling`` as explicit scenarios (``mc-0000`` …), run by every controller.

    Parameters
    ----------
    sampling : SamplingConfig
    Ts : float
        The study's sample time.

    Returns
    -------
    tuple of ExplicitScenario
    """
    keys = list(sampling_ranges())
    scenarios = []
    for i, row in enumerate(sampling.draws()):
        v = dict(zip(keys, (float(x) for x in row), strict=True))
        if v["amplitude"] > 0:
            spec = (
                ("kind", "sinusoid"),
                ("amplitude", [v["amplitude"], v["amplitude"]]),
                ("frequency", v["frequency"]),
                ("phase", v["phase"]),
            )
            label = (
                f"sinusoid {v['amplitude']:.3g} at {v['frequency']:.3g} Hz, phase {v['phase']:.3g}"
            )
            disturbance = DisturbanceEntry(label, spec)
        else:
            disturbance = DisturbanceEntry("none")
        scenarios.append(
            ExplicitScenario(
                label=LABEL.format(i),
                disturbance=disturbance,
                mass=MassEntry(m0=v["m0"], m1=v["m1"], l=v["l"]),
                initial_angles=(v["q1_0"], v["q2_0"]),
                measurement_noise=NoiseEntry(),
                u_max=float(declared(SCENARIO, "u_max", NumberKey).fixed_default()),
                Ts=Ts,
            )
        )
    return tuple(scenarios)
