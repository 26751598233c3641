"""Sample-period sweep of tracking and chattering: sta-smc against smooth baselines.

Each run is the paper's case (20 s, q(0) = (0.2, 0.2), the printed reference, no
disturbance) on the nominal plant or a mismatched pendulum mass, at Ts in :data:`SWEEP_TS`
with one RK4 step per sample. Measures, with the tail t ≥ T/2, u_k the input held over
[t_k, t_k+1) (the last, never applied, left out) and both inputs summed or maximised as said:

* ``rms_tail``: :func:`~study.sim.metrics.combined_tail_rms` (rad);
* ``u_tv``: TV(u) = Σ_k Σ_i |u_i,k+1 − u_i,k| over the run (N), the study's measure;
* ``du_rms``: RMS over the tail and both inputs of (u_i,k+1 − u_i,k) / Ts (N/s), the slew rate;
* ``hf_rms``: max_i of the RMS of u_i above :data:`CUTOFF_HZ` over the tail (N), from the
  Hann-windowed periodogram of the full-rate u (linear trend removed): √(Σ_{f > f_c} P(f) Δf);
* ``period2``: max_i of the RMS over the tail of (u_i,k+1 − 2 u_i,k + u_i,k−1) / 4 (N), the
  amplitude of the period-2 oscillation of u: a (−1)^k gives a, a smooth u ~ ü Ts² / 4 (the
  second difference weighs frequency f by sin²(π f Ts), 1 at the Nyquist frequency);
* ``s_flips``: share of tail samples at which s_1 changes sign (1: every sample).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.signal import periodogram

from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.registry import make_controller
from study.sim.metrics import combined_tail_rms, tail_rms, total_variation
from study.sim.result import SimulationResult
from study.sim.simulator import SimulationSettings, simulate

__all__ = [
    "CUTOFF_HZ",
    "SWEEP_CONTROLLERS",
    "SWEEP_PLANTS",
    "SWEEP_TS",
    "ChatterMeasures",
    "chatter_measures",
    "loglog_slope",
    "sta_term_variation",
    "ts_sweep",
]

SWEEP_TS = (2.5e-4, 5e-4, 1e-3, 2e-3)
"""Sample periods of the sweep, s."""
CUTOFF_HZ = 25.0
"""Cut-off of ``hf_rms``, Hz (the study's chattering cut-off)."""
SWEEP_CONTROLLERS: dict[str, tuple[str, dict[str, Any]]] = {
    "sta-smc (Levant gains)": ("sta-smc", {}),
    "sta-smc (Moreno–Osorio gains)": ("sta-smc", {"gains": "moreno-osorio"}),
    "smc-boundary": ("smc-boundary", {}),
}
"""Label → (registry name, parameters) of the swept controllers (the AFSMC is left out: its
runs cost four times an sta-smc run, and its tail RMS and TV(u) do not change with Ts)."""
SWEEP_PLANTS: dict[str, float] = {"nominal": 1.0, "m1 × 0.5": 0.5, "m1 × 2": 2.0}
"""Scenario label → pendulum-mass factor of the true plant."""


@dataclass(frozen=True)
class ChatterMeasures:
    """The measures of one run (module docstring); NaN for a failed run.

    Attributes
    ----------
    rms_tail : float
        Combined tail RMS of the tracking error, rad.
    u_tv : float
        TV(u) over the run, N.
    du_rms : float
        RMS slew rate of u over the tail and both inputs, N/s.
    hf_rms : float
        Largest over the inputs of the RMS of u above the cut-off over the tail, N.
    period2 : float
        Largest over the inputs of the amplitude of u's period-2 oscillation over the tail, N.
    s_flips : float
        Share of tail samples at which s_1 changes sign (1: every sample).
    success : bool
        Whether the run succeeded (False: every measure NaN).
    """

    rms_tail: float
    u_tv: float
    du_rms: float
    hf_rms: float
    period2: float
    s_flips: float
    success: bool


def chatter_measures(result: SimulationResult, cutoff_hz: float = CUTOFF_HZ) -> ChatterMeasures:
    """The tracking and chattering measures of the module docstring for one run.

    Parameters
    ----------
    result : SimulationResult
        A run of at least 8 samples.
    cutoff_hz : float
        Cut-off of ``hf_rms``, Hz.

    Returns
    -------
    ChatterMeasures
    """
    if not result.success:
        nan = math.nan
        return ChatterMeasures(nan, nan, nan, nan, nan, nan, False)
    t = result.time
    Ts = float(t[1] - t[0])
    tail = t >= t[-1] / 2
    rms = tail_rms(result.errors[tail])
    u_tail = result.inputs[tail][:-1]
    du = np.diff(u_tail, axis=0) / Ts
    f, P = periodogram(u_tail, fs=1.0 / Ts, window="hann", detrend="linear", axis=0)
    hf = np.sqrt(np.sum(P[f > cutoff_hz], axis=0) * (f[1] - f[0]))
    second = np.diff(u_tail, n=2, axis=0) / 4
    period2 = np.sqrt(np.mean(second**2, axis=0))
    s = result.sliding[tail, 0]
    return ChatterMeasures(
        rms_tail=combined_tail_rms(float(rms[0]), float(rms[1])),
        u_tv=total_variation(result.inputs[:-1]),
        du_rms=float(np.sqrt(np.mean(du**2))),
        hf_rms=float(np.max(hf)),
        period2=float(np.max(period2)),
        s_flips=float(np.mean(np.sign(s[1:]) != np.sign(s[:-1]))),
        success=True,
    )


def ts_sweep(
    controllers: Mapping[str, tuple[str, dict[str, Any]]] | None = None,
    plants: Mapping[str, float] | None = None,
    sample_periods: Sequence[float] = SWEEP_TS,
    T: float = 20.0,
) -> list[dict[str, Any]]:
    """Run every controller on every plant at every Ts; one row per run.

    Parameters
    ----------
    controllers : mapping, optional
        Label → (registry name, parameters); default :data:`SWEEP_CONTROLLERS`.
    plants : mapping, optional
        Scenario label → pendulum-mass factor; default :data:`SWEEP_PLANTS`.
    sample_periods : sequence of float
        Ts values, s.
    T : float
        Duration, s.

    Returns
    -------
    list of dict
        ``controller``, ``scenario``, ``Ts`` and the fields of :class:`ChatterMeasures`.
    """
    controllers = SWEEP_CONTROLLERS if controllers is None else controllers
    plants = SWEEP_PLANTS if plants is None else plants
    rows = []
    for label, (name, params) in controllers.items():
        controller = make_controller(name, **params)
        for scenario, m1 in plants.items():
            plant: PendulumParameters = NOMINAL.scaled(m1=m1)
            for Ts in sample_periods:
                result = simulate(controller, plant, settings=SimulationSettings(T=T, Ts=Ts))
                measures = chatter_measures(result)
                rows.append(
                    {"controller": label, "scenario": scenario, "Ts": Ts, **asdict(measures)}
                )
    return rows


def loglog_slope(x: Sequence[float], y: Sequence[float]) -> float:
    """Least-squares slope of log y against log x (NaN if fewer than 2 finite positive pairs).

    Parameters
    ----------
    x : sequence of float
        The abscissae (e.g. the sample periods, s).
    y : sequence of float
        The values, as many; a pair with a value that is not finite and positive, on either
        side, is left out.

    Returns
    -------
    float
        The slope of the least-squares line through the pairs (log x, log y).
    """
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(xs[ok]), np.log(ys[ok]), 1)[0])


def sta_term_variation(result: SimulationResult, k1: float, k2: float) -> tuple[float, float]:
    """Tail TV of the two parts of the STA term v_1 = k1 |s_1|^½ sgn s_1 + ν_1 (rad/s²).

    From the recorded s_1: TV(k1 |s|^½ sgn s) = Σ_k |Δ(k1 |s_k|^½ sgn s_k)| and
    TV(ν) = Σ_k |Δν_k| = Σ_k k2 Ts |sgn s_k| (ν̇ = k2 sgn s, explicit Euler), over the tail.

    Parameters
    ----------
    result : SimulationResult
        An sta-smc run (its ``sliding`` holds s).
    k1, k2 : float
        Its gains on output 1.

    Returns
    -------
    (float, float)
        TV of the k1 term and of ν.
    """
    t = result.time
    Ts = float(t[1] - t[0])
    s = result.sliding[t >= t[-1] / 2, 0]
    root = k1 * np.sqrt(np.abs(s)) * np.sign(s)
    return float(np.sum(np.abs(np.diff(root)))), float(k2 * Ts * np.sum(np.abs(np.sign(s[:-1]))))
