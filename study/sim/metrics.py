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

import numba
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
    """IAE = Σ_k Σ_i |e_i,k| Ts (rad·s).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    e : ndarray, shape (n, 2)
        Tracking errors e_i,k of both outputs, rad.

    Returns
    -------
    float
        The IAE, rad·s (0 for a single sample: Ts is then 0).
    """
    return float(np.sum(np.abs(e)) * _step(t))


def integral_square_error(t: np.ndarray, e: np.ndarray) -> float:
    """ISE = Σ_k Σ_i e_i,k² Ts (rad²·s).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    e : ndarray, shape (n, 2)
        Tracking errors e_i,k of both outputs, rad.

    Returns
    -------
    float
        The ISE, rad²·s (0 for a single sample: Ts is then 0).
    """
    return float(np.sum(e**2) * _step(t))


def integral_time_abs_error(t: np.ndarray, e: np.ndarray) -> float:
    """ITAE = Σ_k t_k Σ_i |e_i,k| Ts (rad·s²).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    e : ndarray, shape (n, 2)
        Tracking errors e_i,k of both outputs, rad.

    Returns
    -------
    float
        The ITAE, rad·s² (0 for a single sample: Ts is then 0).
    """
    return float(np.sum(t[:, None] * np.abs(e)) * _step(t))


def tail_rms(e: np.ndarray) -> np.ndarray:
    """RMS per output over the given (tail) samples: √(mean_k e_i,k²) (rad).

    Parameters
    ----------
    e : ndarray, shape (m, k)
        Errors of k outputs (the study's two angles) at the tail's m samples, rad.

    Returns
    -------
    ndarray, shape (k,)
        The RMS of each output, rad (NaN for no samples).
    """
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
    """First t_k after which max_i |e_i| ≤ band holds to the end (s); NaN if it never does.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    e : ndarray, shape (n, 2)
        Tracking errors e_i,k of both outputs, rad.
    band : float
        The settling band, rad.

    Returns
    -------
    float
        The settling time, s: t_0 if the errors never leave the band, NaN if the last sample
        is outside it.
    """
    # max_i |e_i| per sample, column by column: np.max(axis=1) over 2 columns is ~30x slower
    worst = functools.reduce(np.maximum, np.abs(e).T)
    outside = np.flatnonzero(worst > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return math.nan
    return float(t[outside[-1] + 1])


def total_variation(u: np.ndarray) -> float:
    """TV(u) = Σ_k Σ_i |u_i,k+1 − u_i,k| (N): the study's chattering measure.

    Parameters
    ----------
    u : ndarray, shape (n, 2)
        The control of both inputs at the samples (N for the study's force).

    Returns
    -------
    float
        The total variation, unit of u (0 for fewer than two samples).
    """
    return float(np.sum(np.abs(np.diff(u, axis=0))))


def chatter_share(t: np.ndarray, u: np.ndarray, cutoff_hz: float) -> float:
    """Share of u's power above ``cutoff_hz``: Σ_{f > f_c} P(f) / Σ_{f > 0} P(f).

    P is the periodogram |FFT(u_i − mean u_i)|² of each input over the given samples, summed
    over inputs. 0 for a smooth control, close to 1 for switching at the sample rate.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    u : ndarray, shape (n, 2)
        The control of both inputs at the samples (N for the study's force).
    cutoff_hz : float
        Cut-off frequency f_c, Hz.

    Returns
    -------
    float
        The share, from 0 to 1: NaN for fewer than 4 samples, 0 for a constant control.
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

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    u : ndarray, shape (n, 2)
        The control of both inputs at the samples (N for the study's force).
    cutoff_hz : float
        Cut-off frequency f_c, Hz.

    Returns
    -------
    float
        P_hf, unit of u squared (N² for the study's force); NaN for fewer than 4 samples.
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

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times t_k = k Ts, s (evenly spaced: Ts is t_1 − t_0).
    u : ndarray, shape (n, 2)
        The control of both inputs at the samples (N for the study's force).

    Returns
    -------
    float
        The RMS rate, unit of u per s (N/s for the study's force); NaN for fewer than 2
        samples.
    """
    if len(t) < 2:
        return math.nan
    rate = np.diff(u, axis=0) / _step(t)
    return float(np.sqrt(np.sum(np.mean(rate**2, axis=0))))


def carriage_travel(carriage: np.ndarray) -> float:
    """Largest distance of the carriage from its start, max_k |(xc, yc)_k − (xc, yc)_0| (m).

    Parameters
    ----------
    carriage : ndarray, shape (n, 4)
        The carriage states (xc, yc, ẋc, ẏc) at the samples, m and m/s.

    Returns
    -------
    float
        The travel, m (NaN for no samples, or when any position is NaN).
    """
    if len(carriage) == 0:
        return math.nan
    return float(np.max(np.hypot(carriage[:, 0] - carriage[0, 0], carriage[:, 1] - carriage[0, 1])))


def carriage_speed_peak(carriage: np.ndarray) -> float:
    """Peak carriage speed, max_k |(ẋc, ẏc)_k| (m/s).

    Parameters
    ----------
    carriage : ndarray, shape (n, 4)
        The carriage states (xc, yc, ẋc, ẏc) at the samples, m and m/s.

    Returns
    -------
    float
        The peak speed, m/s (NaN for no samples, or when any velocity is NaN).
    """
    if len(carriage) == 0:
        return math.nan
    return float(np.max(np.hypot(carriage[:, 2], carriage[:, 3])))


def _step(t: np.ndarray) -> float:
    return float(t[1] - t[0]) if len(t) > 1 else 0.0


# The fused passes of compute_metrics. They compute the numbers of the functions above, bit for
# bit, in fewer passes over the samples: every element is the same IEEE operation (a difference,
# a product, a quotient, a hypot), the sums numpy takes pairwise over a whole contiguous array
# (np.sum of |e|, e², …) are still taken by numpy over the same array, and the sums numpy takes
# along axis 0 of an (m, 2) array (np.mean(…, axis=0): sequential, from 0.0) are taken here in
# the same order. tests/test_metrics_fused.py checks them against the functions above.


@numba.njit(cache=True)
def _error_pass(
    t: np.ndarray,
    reference: np.ndarray,
    states: np.ndarray,
    tail: int,
    band: float,
    abs_e: np.ndarray,
    square_e: np.ndarray,
    time_abs_e: np.ndarray,
) -> tuple[float, float, float, int]:
    """Fill |e|, e², t|e| (n, 2); return the tail's Σe² per output (sequential, from row
    ``tail``), the tail's max |e| (NaN if any is) and the last sample outside ``band``
    (:func:`settling_time`; −1 if none)."""
    sum0 = 0.0
    sum1 = 0.0
    worst = 0.0
    last_outside = -1
    for k in range(t.shape[0]):
        e0 = reference[k, 0] - states[k, 0]
        e1 = reference[k, 1] - states[k, 1]
        a0 = abs(e0)
        a1 = abs(e1)
        abs_e[k, 0] = a0
        abs_e[k, 1] = a1
        square_e[k, 0] = e0 * e0
        square_e[k, 1] = e1 * e1
        time_abs_e[k, 0] = t[k] * a0
        time_abs_e[k, 1] = t[k] * a1
        if not (math.isnan(a0) or math.isnan(a1)) and max(a0, a1) > band:
            last_outside = k  # np.maximum propagates NaN, and NaN > band is False
        if k >= tail:
            sum0 += e0 * e0
            sum1 += e1 * e1
            if math.isnan(a0) or math.isnan(a1):
                worst = math.nan
            elif not math.isnan(worst):
                worst = max(worst, a0, a1)
    return sum0, sum1, worst, last_outside


@numba.njit(cache=True)
def _centered_rates(u: np.ndarray, step: float, out: np.ndarray) -> tuple[float, float]:
    """out = u − mean_k u (u: (m, 2)), the mean as np.mean(u, axis=0) takes it; return
    mean_k ((u_i,k+1 − u_i,k) / step)² per input, as :func:`rate_rms` takes it (both sums
    sequential, from 0.0, in the pass that sums u)."""
    m = u.shape[0]
    sum0 = 0.0
    sum1 = 0.0
    rate0 = 0.0
    rate1 = 0.0
    for k in range(m):
        sum0 += u[k, 0]
        sum1 += u[k, 1]
        if k + 1 < m:
            r0 = (u[k + 1, 0] - u[k, 0]) / step
            r1 = (u[k + 1, 1] - u[k, 1]) / step
            rate0 += r0 * r0
            rate1 += r1 * r1
    mean0 = sum0 / m
    mean1 = sum1 / m
    for k in range(m):
        out[k, 0] = u[k, 0] - mean0
        out[k, 1] = u[k, 1] - mean1
    return rate0 / (m - 1), rate1 / (m - 1)


@numba.njit(cache=True)
def _input_sums(spectrum: np.ndarray, power: np.ndarray) -> None:
    """power_k = Σ_i spectrum_k,i (np.sum(spectrum, axis=1) of two inputs)."""
    for k in range(spectrum.shape[0]):
        power[k] = spectrum[k, 0] + spectrum[k, 1]


@numba.njit(cache=True)
def _peak_hypot(x: np.ndarray, y: np.ndarray, x0: float, y0: float) -> float:
    """max_k hypot(x_k − x0, y_k − y0) as np.max(np.hypot(…)) takes it (NaN if any is).

    hypot is slow; the peak is found among the samples whose x² + y² is within 1e-9 of the
    largest (hypot's error, < 1 ulp, and the sum's, < 2 ulp, are far smaller, so no other
    sample can hold the peak). A sum that is not finite or underflows (a carriage at rest)
    takes the plain pass.
    """
    n = x.shape[0]
    largest = 0.0
    finite = True
    for k in range(n):
        dx = x[k] - x0
        dy = y[k] - y0
        square = dx * dx + dy * dy
        if not math.isfinite(square):
            finite = False
            break
        largest = max(largest, square)
    peak = 0.0
    if finite and largest > 1e-280:
        threshold = largest * (1.0 - 1e-9)
        for k in range(n):
            dx = x[k] - x0
            dy = y[k] - y0
            if dx * dx + dy * dy >= threshold:
                peak = max(peak, math.hypot(dx, dy))
        return peak
    for k in range(n):
        dx = x[k] - x0
        dy = y[k] - y0
        h = 0.0 if dx == 0.0 and dy == 0.0 else math.hypot(dx, dy)  # e.g. a carriage at rest
        if math.isnan(h):
            return math.nan
        peak = max(peak, h)
    return peak


@numba.njit(cache=True)
def _largest_squares(carriage: np.ndarray) -> tuple[float, float]:
    """The largest (xc − xc_0)² + (yc − yc_0)² and ẋc² + ẏc² over the samples, in one pass: the
    first pass of :func:`_peak_hypot` for both peaks (NaN for a peak with a sum not finite)."""
    x0 = carriage[0, 0]
    y0 = carriage[0, 1]
    travel = 0.0
    speed = 0.0
    for k in range(carriage.shape[0]):
        dx = carriage[k, 0] - x0
        dy = carriage[k, 1] - y0
        vx = carriage[k, 2]  # − 0.0 in _peak_hypot: the same value
        vy = carriage[k, 3]
        square = dx * dx + dy * dy
        speed_square = vx * vx + vy * vy
        if not math.isfinite(square):
            travel = math.nan
        elif not math.isnan(travel):
            travel = max(travel, square)
        if not math.isfinite(speed_square):
            speed = math.nan
        elif not math.isnan(speed):
            speed = max(speed, speed_square)
    return travel, speed


@numba.njit(cache=True)
def _peaks_near(carriage: np.ndarray, travel: float, speed: float) -> tuple[float, float]:
    """The second pass of :func:`_peak_hypot` for both peaks, in one pass: the largest hypot
    among the samples whose sum is within 1e-9 of the largest (``travel``, ``speed``)."""
    x0 = carriage[0, 0]
    y0 = carriage[0, 1]
    travel_threshold = travel * (1.0 - 1e-9)
    speed_threshold = speed * (1.0 - 1e-9)
    travel_peak = 0.0
    speed_peak = 0.0
    for k in range(carriage.shape[0]):
        dx = carriage[k, 0] - x0
        dy = carriage[k, 1] - y0
        vx = carriage[k, 2]
        vy = carriage[k, 3]
        if dx * dx + dy * dy >= travel_threshold:
            travel_peak = max(travel_peak, math.hypot(dx, dy))
        if vx * vx + vy * vy >= speed_threshold:
            speed_peak = max(speed_peak, math.hypot(vx, vy))
    return travel_peak, speed_peak


def _carriage_peaks(carriage: np.ndarray) -> tuple[float, float]:
    """:func:`carriage_travel` and :func:`carriage_speed_peak`, bit for bit.

    Both peaks in two passes over the carriage (:func:`_largest_squares`, :func:`_peaks_near`),
    each the pass of :func:`_peak_hypot` for the two at once; when either peak's sums are not
    finite or underflow, each is :func:`_peak_hypot` on its own.
    """
    travel, speed = _largest_squares(carriage)
    if travel > 1e-280 and speed > 1e-280:  # finite (NaN > x is False), not at rest
        return _peaks_near(carriage, travel, speed)
    travel = _peak_hypot(carriage[:, 0], carriage[:, 1], carriage[0, 0], carriage[0, 1])
    speed = _peak_hypot(carriage[:, 2], carriage[:, 3], 0.0, 0.0)
    return travel, speed


@numba.njit(cache=True)
def _force_pass(u: np.ndarray, square_u: np.ndarray, step_u: np.ndarray) -> float:
    """Fill u² (m, 2) and |u_k+1 − u_k| (m − 1, 2) of the applied force u (m, 2); return
    max_k,i |u_i,k| as np.max(np.abs(u)) takes it (NaN if any is)."""
    m = u.shape[0]
    peak = 0.0
    for k in range(m):
        u0 = u[k, 0]
        u1 = u[k, 1]
        square_u[k, 0] = u0 * u0
        square_u[k, 1] = u1 * u1
        if k + 1 < m:
            step_u[k, 0] = abs(u[k + 1, 0] - u0)
            step_u[k, 1] = abs(u[k + 1, 1] - u1)
        if math.isnan(u0) or math.isnan(u1):
            peak = math.nan
        elif not math.isnan(peak):
            peak = max(peak, abs(u0), abs(u1))
    return peak


def _force_metrics(applied: np.ndarray, step: float) -> dict[str, float]:
    """``u_energy``, ``u_peak`` and ``u_tv`` of the applied force (m ≥ 1 samples, (m, 2)).

    A C-contiguous force (the simulator's) takes one pass (:func:`_force_pass`) filling the
    arrays that numpy's pairwise sums take, with the same elements in the same order as
    ``applied**2`` and ``np.abs(np.diff(applied, axis=0))``; any other layout takes those
    expressions.
    """
    if not (applied.flags.c_contiguous and applied.dtype == np.float64):
        return {
            "u_energy": float(np.sum(applied**2) * step),
            "u_peak": float(np.max(np.abs(applied))),
            "u_tv": total_variation(applied),
        }
    m = applied.shape[0]
    square_u, step_u = np.empty((m, 2)), np.empty((m - 1, 2))
    peak = _force_pass(applied, square_u, step_u)
    return {
        "u_energy": float(np.sum(square_u) * step),
        "u_peak": float(peak),
        "u_tv": float(np.sum(step_u)),
    }


def _tail_control_metrics(t: np.ndarray, u: np.ndarray, cutoff_hz: float) -> dict[str, float]:
    """``chatter_hf_share``, ``u_hf_power`` and ``u_rate_rms`` of the tail's samples ``t``, ``u``
    (C-contiguous (m, 2)): one spectrum for the first two (:func:`chatter_share`,
    :func:`high_frequency_power`, :func:`rate_rms`)."""
    m = len(t)
    if m < 4:
        return {
            "chatter_hf_share": chatter_share(t, u, cutoff_hz),
            "u_hf_power": high_frequency_power(t, u, cutoff_hz),
            "u_rate_rms": rate_rms(t, u),
        }
    step = _step(t)
    centered = np.empty((m, 2))
    rate0, rate1 = _centered_rates(u, step, centered)
    freqs = np.fft.rfftfreq(m, d=step)
    spectrum = np.abs(np.fft.rfft(centered, axis=0)) ** 2
    power = np.empty(len(freqs))
    _input_sums(spectrum, power)
    above = int(np.searchsorted(freqs, cutoff_hz, side="right"))  # freqs > cutoff: a suffix
    total = float(np.sum(power[1:]))
    share = 0.0 if total == 0.0 else float(np.sum(power[above:]) / total)
    weights = np.full(len(freqs), 2.0)
    weights[0] = 1.0
    if m % 2 == 0:
        weights[-1] = 1.0
    hf_power = float(np.sum(weights[above:, None] * spectrum[above:]) / m**2)
    return {
        "chatter_hf_share": share,
        "u_hf_power": hf_power,
        "u_rate_rms": float(np.sqrt(np.sum(np.array([rate0, rate1])))),
    }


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
    if result.carriage is not None and len(result.carriage) > 0:
        travel, speed = _carriage_peaks(result.carriage)
        row.update(carriage_travel=travel, carriage_speed_peak=speed)
    n = len(t)
    if not result.success or n < 2:
        return row
    force = result.applied_force  # the actuator's output, or the held command
    applied = force[:-1]  # the last sample's u is never applied
    t_tail = t[-1] / 2 if tail_start is None else tail_start
    tail = int(np.searchsorted(t, t_tail, side="left"))  # t ≥ t_tail: a suffix of the samples
    abs_e, square_e, time_abs_e = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    sum0, sum1, worst_tail, last_outside = _error_pass(
        t, result.reference, result.states, tail, settle_band, abs_e, square_e, time_abs_e
    )
    if tail >= n:
        np.max(abs_e[tail:])  # an empty tail raises as np.max does
    count = n - tail
    rms = np.sqrt(np.array([sum0 / count, sum1 / count]))  # tail_rms
    if last_outside < 0:
        settle = float(t[0])
    elif last_outside == n - 1:
        settle = math.nan
    else:
        settle = float(t[last_outside + 1])
    step = _step(t)
    row.update(
        iae=float(np.sum(abs_e) * step),
        ise=float(np.sum(square_e) * step),
        itae=float(np.sum(time_abs_e) * step),
        rms_tail_q1=float(rms[0]),
        rms_tail_q2=float(rms[1]),
        rms_tail=combined_tail_rms(float(rms[0]), float(rms[1])),
        max_abs_err_tail=float(worst_tail),
        tracked=bool(worst_tail <= track_band),
        settling_time=settle,
        **_force_metrics(applied, step),
        theta_drift_final=float(result.adaptation[-1, 0]),
        w_drift_final=float(result.adaptation[-1, 1]),
    )
    tail_force = np.ascontiguousarray(force[tail : n - 1], dtype=np.float64)
    row.update(_tail_control_metrics(t[tail : n - 1], tail_force, chatter_cutoff_hz))
    return row
