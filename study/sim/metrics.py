"""Metrics of one run: each defined once here, with its formula.

Notation: samples t_k = k Ts, k = 0 … n−1; e_i,k = y_d,i(t_k) − y_i(t_k) (eq. 2); u_k the
control held over [t_k, t_k+1); the *tail* is t_k ≥ t_tail (default: the second half of the
run). Sums over i run over both outputs / inputs.

Tracking and effort metrics are computed on successful runs only and are NaN on a failed
run: a run that fell at 0.4 s would otherwise look "cheap". ``success``, ``t_fail``,
``cause`` and ``message`` say what happened instead. The carriage metrics are the exception:
they are computed on every run that recorded its carriage, up to the failure, since how far
the carriage went before a run failed (e.g. off its track) is the point. The learning columns
(:data:`study.sim.learning_metrics.LEARNING_COLUMNS`) are NaN here; the runner fills them for a
study that asks for them (``[metrics] learning = true``).

The effort and chattering metrics (``u_energy``, ``u_peak``, ``u_tv``, ``chatter_hf_share``,
``u_hf_power``, ``u_rate_rms``) are computed in the worker from every sample of the force the
plant felt, never from the stored series, which keep every ``output.store_every``-th sample
only (their ``afsmc.decimation`` metadata says by how much,
:func:`study.sim.series.decimation_meta`). With the ideal actuator that force is the command held
over each sample; with a real actuator (:mod:`afsmc.hardware.actuator`) it is the actuator's output
at the samples (``applied``), so the chattering metrics say what the drive delivers, not what the
controller asked for.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from study.sim.learning_metrics import LEARNING_COLUMNS
from study.sim.result import SimulationResult

__all__ = [
    "METRIC_COLUMNS",
    "carriage_speed_peak",
    "carriage_travel",
    "chatter_share",
    "combined_tail_rms",
    "compute_metrics",
    "high_frequency_power",
    "integral_abs_error",
    "integral_square_error",
    "integral_time_abs_error",
    "rate_rms",
    "settling_time",
    "tail_rms",
    "total_variation",
]

METRIC_COLUMNS = (
    "success",
    "tracked",
    "t_fail",
    "cause",
    "message",
    "iae",
    "ise",
    "itae",
    "rms_tail_q1",
    "rms_tail_q2",
    "rms_tail",
    "max_abs_err_tail",
    "settling_time",
    "u_energy",
    "u_peak",
    "u_tv",
    "chatter_hf_share",
    "u_hf_power",
    "u_rate_rms",
    "theta_drift_final",
    "w_drift_final",
    "carriage_travel",
    "carriage_speed_peak",
    *LEARNING_COLUMNS,
    "wall_time",
)


def integral_abs_error(t: np.ndarray, e: np.ndarray) -> float:
    """IAE = Σ_k Σ_i |e_i,k| Ts (rad·s)."""
    return float(np.sum(np.abs(e)) * _step(t))


def integral_square_error(t: np.ndarray, e: np.ndarray) -> float:
    """ISE = Σ_k Σ_i e_i,k² Ts (rad²·s)."""
    return float(np.sum(e**2) * _step(t))


def integral_time_abs_error(t: np.ndarray, e: np.ndarray) -> float:
    """ITAE = Σ_k t_k Σ_i |e_i,k| Ts (rad·s²)."""
    return float(np.sum(t[:, None] * np.abs(e)) * _step(t))


def tail_rms(e: np.ndarray) -> np.ndarray:
    """RMS per output over the given (tail) samples: √(mean_k e_i,k²) (rad)."""
    return np.sqrt(np.mean(e**2, axis=0))


def combined_tail_rms(rms_q1: float, rms_q2: float) -> float:
    """Tail RMS over both angles: √((rms_tail_q1² + rms_tail_q2²) / 2) (rad).

    The study's headline tracking metric (column ``rms_tail``): the tail window is the one of
    :func:`compute_metrics` (t_k ≥ t_tail, default the second half of the run), so it equals
    √(mean_k mean_i e_i,k²) over the tail. NaN when either input is NaN (a failed run).

    Parameters
    ----------
    rms_q1, rms_q2 : float
        :func:`tail_rms` of each output, rad.

    Returns
    -------
    float
        The combined tail RMS, rad.
    """
    return math.sqrt((rms_q1 * rms_q1 + rms_q2 * rms_q2) / 2)


def settling_time(t: np.ndarray, e: np.ndarray, band: float) -> float:
    """First t_k after which max_i |e_i| ≤ band holds to the end (s); NaN if it never does."""
    # max_i |e_i| per sample, column by column: np.max(axis=1) over 2 columns is ~30x slower
    worst = functools.reduce(np.maximum, np.abs(e).T)
    outside = np.flatnonzero(worst > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return math.nan
    return float(t[outside[-1] + 1])


def total_variation(u: np.ndarray) -> float:
    """TV(u) = Σ_k Σ_i |u_i,k+1 − u_i,k| (N): the study's chattering measure."""
    return float(np.sum(np.abs(np.diff(u, axis=0))))


def chatter_share(t: np.ndarray, u: np.ndarray, cutoff_hz: float) -> float:
    """Share of u's power above ``cutoff_hz``: Σ_{f > f_c} P(f) / Σ_{f > 0} P(f).

    P is the periodogram |FFT(u_i − mean u_i)|² of each input over the given samples, summed
    over inputs. 0 for a smooth control, close to 1 for switching at the sample rate.
    """
    if len(t) < 4:
        return math.nan
    freqs = np.fft.rfftfreq(len(t), d=_step(t))
    power = np.sum(np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)) ** 2, axis=1)
    total = float(np.sum(power[1:]))
    if total == 0.0:
        return 0.0
    return float(np.sum(power[freqs > cutoff_hz]) / total)


def high_frequency_power(t: np.ndarray, u: np.ndarray, cutoff_hz: float) -> float:
    """Mean power of u above ``cutoff_hz``, summed over the inputs (unit of u, squared).

    P_hf = Σ_i Σ_{f_k > f_c} w_k |U_i(f_k)|² / n², with U_i the DFT of u_i − mean u_i over the
    n given samples and w_k = 2 for the bins that stand for a pair of frequencies ±f_k (1 at
    the Nyquist bin). By Parseval this is the part of mean_k Σ_i (u_i,k − ū_i)² carried by
    frequencies above the cut-off: a sinusoid of amplitude A on a bin above it gives A²/2, one
    below it 0. Computed from every sample the controller applied, never from the decimated
    stored series (whose Nyquist frequency can be below the cut-off).
    """
    n = len(t)
    if n < 4:
        return math.nan
    freqs = np.fft.rfftfreq(n, d=_step(t))
    spectrum = np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)) ** 2
    weights = np.full(len(freqs), 2.0)
    weights[0] = 1.0
    if n % 2 == 0:
        weights[-1] = 1.0  # the Nyquist bin has no mirror
    above = freqs > cutoff_hz
    return float(np.sum(weights[above, None] * spectrum[above]) / n**2)


def rate_rms(t: np.ndarray, u: np.ndarray) -> float:
    """RMS rate of change of u: √(Σ_i mean_k ((u_i,k+1 − u_i,k) / Ts)²) (unit of u per s).

    The slew an actuator must follow; for u_i = A sin(2π f t) sampled at Ts over whole
    periods it is A (2 / Ts) sin(π f Ts) / √2 per input, → A 2π f / √2 as Ts → 0.
    """
    if len(t) < 2:
        return math.nan
    rate = np.diff(u, axis=0) / _step(t)
    return float(np.sqrt(np.sum(np.mean(rate**2, axis=0))))


def carriage_travel(carriage: np.ndarray) -> float:
    """Largest distance of the carriage from its start, max_k |(xc, yc)_k − (xc, yc)_0| (m)."""
    if len(carriage) == 0:
        return math.nan
    return float(np.max(np.hypot(carriage[:, 0] - carriage[0, 0], carriage[:, 1] - carriage[0, 1])))


def carriage_speed_peak(carriage: np.ndarray) -> float:
    """Peak carriage speed, max_k |(ẋc, ẏc)_k| (m/s)."""
    if len(carriage) == 0:
        return math.nan
    return float(np.max(np.hypot(carriage[:, 2], carriage[:, 3])))


def _step(t: np.ndarray) -> float:
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


def compute_metrics(
    result: SimulationResult,
    *,
    tail_start: float | None = None,
    settle_band: float = 0.02,
    chatter_cutoff_hz: float = 25.0,
    track_band: float = 0.05,
) -> dict[str, Any]:
    """All metrics of one run, keyed as :data:`METRIC_COLUMNS`.

    Parameters
    ----------
    result : SimulationResult
        The run.
    tail_start : float, optional
        Start of the tail window, s; default half the run's length.
    settle_band : float
        Band of :func:`settling_time`, rad (default 0.02 rad ≈ 1.1°).
    chatter_cutoff_hz : float
        Cut-off of :func:`chatter_share` and :func:`high_frequency_power`, Hz (default 25 Hz,
        two decades above the 0.16 Hz reference; set it to an actuator's bandwidth to measure
        what that actuator cannot follow).
    track_band : float
        ``tracked`` = the run succeeded *and* max_i |e_i| ≤ track_band over the whole tail, rad
        (default 0.05 rad ≈ 2.9°, a quarter of the reference's smaller amplitude). ``success``
        only says the pendulum stayed up; a run can stay up 0.7 rad off its reference.

    Returns
    -------
    dict
        Metric name → value (NaN where undefined, see the module docstring).
    """
    t = result.time
    row: dict[str, Any] = {name: math.nan for name in METRIC_COLUMNS}
    row.update(
        success=bool(result.success),
        tracked=False,
        t_fail=float(result.t_fail),
        cause=result.cause,
        message=result.message,
        wall_time=float(result.wall_time),
    )
    if result.carriage is not None:
        row.update(
            carriage_travel=carriage_travel(result.carriage),
            carriage_speed_peak=carriage_speed_peak(result.carriage),
        )
    if not result.success or len(t) < 2:
        return row
    e = result.errors
    force = result.applied_force  # the actuator's output, or the held command
    applied = force[:-1]  # the last sample's u is never applied
    t_tail = t[-1] / 2 if tail_start is None else tail_start
    tail = t >= t_tail
    rms = tail_rms(e[tail])
    worst_tail = float(np.max(np.abs(e[tail])))
    row.update(
        iae=integral_abs_error(t, e),
        ise=integral_square_error(t, e),
        itae=integral_time_abs_error(t, e),
        rms_tail_q1=float(rms[0]),
        rms_tail_q2=float(rms[1]),
        rms_tail=combined_tail_rms(float(rms[0]), float(rms[1])),
        max_abs_err_tail=worst_tail,
        tracked=bool(worst_tail <= track_band),
        settling_time=settling_time(t, e, settle_band),
        u_energy=float(np.sum(applied**2) * _step(t)),
        u_peak=float(np.max(np.abs(applied))),
        u_tv=total_variation(applied),
        chatter_hf_share=chatter_share(t[tail][:-1], force[tail][:-1], chatter_cutoff_hz),
        u_hf_power=high_frequency_power(t[tail][:-1], force[tail][:-1], chatter_cutoff_hz),
        u_rate_rms=rate_rms(t[tail][:-1], force[tail][:-1]),
        theta_drift_final=float(result.adaptation[-1, 0]),
        w_drift_final=float(result.adaptation[-1, 1]),
    )
    return row
