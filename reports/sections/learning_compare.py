"""Both AFSMCs side by side: f against f̂, and the error ratio, along one run each.

The paper's AFSMC and ``afsmc-cl`` run on the exciting reference with the pendulum mass
doubled (m1 × 2), from q(0) = (0.2, 0.2) rad, and each run is replayed for its estimates
(:func:`study.sim.learning_metrics.learning_trace`). The error ratio over time is
RMS(f − f̂)/RMS(f) over consecutive one-second windows, both outputs pooled.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from afsmc.plant import NOMINAL
from afsmc.registry import make_controller
from afsmc.signals.reference import EXCITING_REFERENCE
from reports.render.figures import EmbeddedFigure, embed, new_figure, report_style
from study.sim.learning_metrics import LearningTrace, learning_trace
from study.sim.simulator import SimulationSettings, simulate

__all__ = ["CONTROLLERS", "MASS_FACTOR", "comparison_figure", "comparison_traces", "window_ratio"]

CONTROLLERS = ("afsmc", "afsmc-cl")
"""The two AFSMCs compared."""
MASS_FACTOR = 2.0
"""m1 factor of the true plant."""
_X0 = np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


@functools.cache
def comparison_traces(T: float = 20.0) -> dict[str, LearningTrace]:
    """The replayed runs of :data:`CONTROLLERS` (module docstring), by registry name."""
    plant = NOMINAL.scaled(m1=MASS_FACTOR)
    settings = SimulationSettings(T=T)
    out = {}
    for name in CONTROLLERS:
        controller = make_controller(name)
        result = simulate(controller, plant, _X0, settings=settings, reference=EXCITING_REFERENCE)
        out[name] = learning_trace(controller, result, _X0, settings, plant)
    return out


def window_ratio(trace: LearningTrace, window: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """RMS(f − f̂)/RMS(f) over consecutive windows of ``window`` s: (window mid-times, ratios).

    Both outputs are pooled; a window holding fewer than two samples is left out.

    Parameters
    ----------
    trace : LearningTrace
        A replayed run (:func:`study.sim.learning_metrics.learning_trace`).
    window : float, optional
        Window length, s (default 1); the windows start at t = 0.

    Returns
    -------
    mids : ndarray
        Mid-time of each window kept, s.
    ratios : ndarray
        The error ratio over each of those windows.
    """
    t = trace.time
    edges = np.arange(0.0, t[-1] + window, window)
    mids, ratios = [], []
    for a, b in itertools.pairwise(edges):
        inside = (t >= a) & (t < b)
        if inside.sum() < 2:
            continue
        size = np.sum(trace.f[inside] ** 2)
        mids.append(0.5 * (a + b))
        ratios.append(np.sqrt(np.sum((trace.f[inside] - trace.f_hat[inside]) ** 2) / size))
    return np.array(mids), np.array(ratios)


def comparison_figure() -> EmbeddedFigure:
    """f1 and f̂1 of each AFSMC (top), and each one's error ratio over time (bottom).

    Returns
    -------
    EmbeddedFigure
        The figure, anchor ``learning-side-by-side``, of the runs of
        :func:`comparison_traces` (20 s).
    """
    traces = comparison_traces()
    with report_style():
        fig = new_figure(4.4)
        axes = fig.subplots(2, 2, sharex=True)
        for col, (name, trace) in enumerate(traces.items()):
            ax = axes[0, col]
            ax.plot(trace.time, trace.f[:, 0], color="black", linewidth=0.8, label="f1 (true)")
            ax.plot(trace.time, trace.f_hat[:, 0], color="#1b6ac9", linewidth=0.8, label="f̂1")
            ax.set_title(name, fontsize=8)
            ax.set_ylabel("f1 (rad/s²)")
            ax.legend(fontsize=6, loc="upper right")
            ax = axes[1, col]
            mids, ratios = window_ratio(trace)
            ax.plot(mids, ratios, color="#c93a1b", marker="o", markersize=2, linewidth=0.8)
            ax.axhline(0.5, color="grey", linewidth=0.6, linestyle="--")
            ax.set_ylim(0.0, max(1.1, float(np.nanmax(ratios)) * 1.05) if ratios.size else 1.1)
            ax.set_xlabel("t (s)")
            ax.set_ylabel("RMS(f − f̂)/RMS(f), 1 s windows")
    return embed(
        fig,
        "learning-side-by-side",
        "The paper's AFSMC and afsmc-cl side by side: what each learns of f",
        "Exciting reference, m1 × 2, q(0) = (0.2, 0.2) rad; each run replayed for f̂ "
        "(top: f1 and f̂1; bottom: the error ratio over one-second windows, the dashed line "
        "the target 0.5).",
    )
