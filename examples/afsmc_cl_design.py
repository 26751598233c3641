"""How afsmc-cl's default learning gains were chosen: on training conditions only.

The learning studies (``study/configs/learning*.toml``) test afsmc-cl on the exciting reference
and the paper's, nominal and with m1 × 2, from q(0) = (0.2, 0.2), (−0.2, 0.1), (0.1, −0.2).
Its defaults must not be picked on those runs. This script picks them on conditions none of
the studies reports:

- a multisine with the exciting reference's amplitudes and frequencies but other phases;
- m1 × 1.5 (a smaller gain mismatch than the studies' m1 × 2);
- q(0) = (−0.1, 0.15).

It sweeps the gain basis's sets per angle, the gain correction's rate β and the composite
weight κ. It keeps the design with the smallest worst of RMS(f − f̂)/RMS(f) (nominal plant)
and RMS‖G − Ĝ‖/RMS‖G − G₀‖ (m1 × 1.5). Run it with ``python examples/afsmc_cl_design.py``;
it takes about a minute.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from afsmc.learning_afsmc import make_afsmc_cl
from afsmc.plant import NOMINAL
from afsmc.signals.reference import EXCITING_REFERENCE, MultisineReference
from study.sim.learning_metrics import learning_metrics, learning_trace
from study.sim.simulator import SimulationSettings, simulate

TRAINING_REFERENCE = MultisineReference(
    amplitude=EXCITING_REFERENCE.amplitude,
    omega=EXCITING_REFERENCE.omega,
    phase=((1.0, 0.3, 2.5), (0.2, 1.9, 1.1)),
    offset=(0.0, 0.0),
)
TRAINING_X0 = np.array([-0.1, 0.15, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
TRAINING_MASS = 1.5
GRID = {"gain_sets": (1, 2, 3, 5, 7), "beta": (0.01, 0.03, 0.1), "composite": (1.0, 4.0)}


def score(**design: float) -> tuple[float, float]:
    """(f error on the nominal plant, gain error with m1 × 1.5) of one design; NaN if it fell."""
    settings = SimulationSettings(T=20.0)
    values = []
    for m1, metric in ((1.0, "f_error_ratio"), (TRAINING_MASS, "gain_mismatch_ratio")):
        plant = NOMINAL.scaled(m1=m1)
        controller = make_afsmc_cl(**design)
        run = simulate(
            controller, plant, TRAINING_X0, settings=settings, reference=TRAINING_REFERENCE
        )
        if not run.success:
            values.append(math.nan)
            continue
        trace = learning_trace(controller, run, TRAINING_X0, settings, plant)
        values.append(learning_metrics(trace)[metric])
    return values[0], values[1]


def main() -> None:
    """Print every design's scores and the chosen one."""
    best: tuple[float, dict[str, float]] | None = None
    for values in itertools.product(*GRID.values()):
        design = dict(zip(GRID, values, strict=True))
        f_error, gain_error = score(**design)
        print(f"{design}: f error {f_error:.3f}, gain error {gain_error:.3f}")
        worst = max(f_error, gain_error)
        if math.isfinite(worst) and (best is None or worst < best[0]):
            best = (worst, design)
    print(
        f"chosen: {best[1] if best else None} (worst of the two errors {best[0] if best else '–'})"
    )


if __name__ == "__main__":
    main()
