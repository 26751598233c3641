"""What a learning controller learned along a run: f̂ against f, Ĝ against G, sample by sample.

A controller with an estimate probe (:mod:`afsmc.estimates`: the paper's AFSMC, ``afsmc-cl``)
is replayed: its kernel runs again over the run's recorded measurements — the plant states,
plus the measurement noise, which is a pure function of (seed, sample, channel) — and the
reference, so it passes through exactly the states z(t_k) of the run (checked: the replayed
u equals the stored u bit for bit, else :class:`ReplayMismatchError`). Before each sample's kernel
call the probe reads f̂, Ĝ and the equivalent control u_eq, and the true plant's f and G
(:func:`afsmc.plant_models.drift_and_gain_scalar_of` of the run's true plant and model) and
the nominal G₀ are evaluated at the true state.

The per-run learning metrics (:data:`LEARNING_COLUMNS`), over the tail window t_k ≥ t_tail
(the second half by default, as every tail metric), Σ over the tail's samples:

* ``f_error_ratio`` = √(Σ‖f − f̂‖² / Σ‖f‖²): 1 for f̂ ≡ 0, 0 for a perfect estimate;
* ``gain_error_ratio`` = √(Σ‖G − Ĝ‖_F² / Σ‖G‖_F²);
* ``gain_mismatch_ratio`` = √(Σ‖G − Ĝ‖_F² / Σ‖G − G₀‖_F²): how much of the gap between the
  true gain and the nominal one the estimate closes (1: none; NaN on the nominal plant, where
  the gap is below 1e-9 of ‖G‖);
* ``learned_share`` = R_eq / (R_eq + R_h), R_eq = √Σ‖u_eq‖², R_h = √Σ‖u − u_eq‖²: the share of
  the control that comes from the learned equivalent control rather than the hitting term;
* ``xi_f_min``, ``xi_f_mean``, ``xi_g_min``, ``xi_g_mean``: min and mean over the whole run of
  ‖ξ‖² of the basis of f̂ and of Ĝ (the paper's basis: ≈ 1/625).

They are NaN for a failed run and for a controller without a probe. A ratio whose denominator
is zero is undefined, so NaN: every tail column when the tail holds no sample (t_tail after the
trace's last sample, which is the run's last applied one, t_{n−1} = T − Ts: ``tail_start = T``
leaves the tail metrics of :mod:`study.sim.metrics` the final sample, the learning columns none),
and ``f_error_ratio`` when f ≡ 0 over the tail (a plant without drift there: no relative error
of f̂ is defined, whatever f̂ is). The replay costs about one more pass of the kernel; a study
asks for it with ``[metrics] learning = true``. The replay is compiled on first use
(:func:`compile_replay`), not when this module is imported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import KERNEL_SIGNATURE, N_DIAGNOSTICS, Controller
from afsmc.estimates import N_ESTIMATES, PROBE_SIGNATURE
from afsmc.lowlevel import borrowed, compiled_for
from afsmc.plant import NOMINAL
from afsmc.plant_models import drift_and_gain_scalar_of, model_code
from afsmc.signals.random_signals import counter_normal
from study.sim.result import SimulationResult

__all__ = [
    "LEARNING_COLUMNS",
    "LearningTrace",
    "ReplayMismatchError",
    "compile_replay",
    "learning_metrics",
    "learning_trace",
    "no_learning_metrics",
]

LEARNING_COLUMNS = (
    "f_error_ratio",
    "gain_error_ratio",
    "gain_mismatch_ratio",
    "learned_share",
    "xi_f_min",
    "xi_f_mean",
    "xi_g_min",
    "xi_g_mean",
)
"""The per-run learning metrics (module docstring), in table order."""

_NO_MISMATCH = 1e-18  # Σ‖G − G₀‖² below 1e-18 Σ‖G‖² (a gap of 1e-9): the nominal plant


class ReplayMismatchError(RuntimeError):
    """The replay did not pass through the run's states (its u differs from the stored u)."""


@dataclass(frozen=True)
class LearningTrace:
    """The replay's series, one row per sample t_k (k < the run's last sample).

    Attributes
    ----------
    time : ndarray (n,)
        The sample times t_k, s.
    f : ndarray (n, 2)
        The true plant's drift f (q̈ = f + G u + H⁻¹ d, rad/s²) at the true state.
    f_hat : ndarray (n, 2)
        The controller's estimate f̂ of the drift.
    G : ndarray (n, 2, 2)
        The true plant's gain G at the true state.
    G_hat : ndarray (n, 2, 2)
        The controller's estimate Ĝ of the gain.
    G_nominal : ndarray (n, 2, 2)
        The nominal model's gain G₀ at the true state.
    u : ndarray (n, 2)
        The control the run stored (its saturated command, ``inputs``), N.
    u_eq : ndarray (n, 2)
        Its equivalent-control part (from the learned model), N.
    xi_norm2 : ndarray (n, 2)
        ‖ξ‖² of the basis of f̂ and of Ĝ.
    """

    time: np.ndarray
    f: np.ndarray
    f_hat: np.ndarray
    G: np.ndarray
    G_hat: np.ndarray
    G_nominal: np.ndarray
    u: np.ndarray
    u_eq: np.ndarray
    xi_norm2: np.ndarray


_vec = numba.types.float64[::1]
_mat = numba.types.float64[:, ::1]
_REPLAY_SIGNATURE = numba.types.float64(
    numba.types.FunctionType(KERNEL_SIGNATURE),
    numba.types.FunctionType(PROBE_SIGNATURE),
    _vec,
    _vec,
    _mat,
    _mat,
    _mat,
    _vec,
    numba.types.int64,
    numba.types.float64,
    _vec,
    numba.types.int64,
    _vec,
    numba.types.int64,
    _mat,
    numba.types.float64,
)


@numba.njit(cache=True)  # for _REPLAY_SIGNATURE alone, on first use: compile_replay
def _replay(
    kernel: Any,
    probe: Any,
    p: np.ndarray,
    z: np.ndarray,
    X: np.ndarray,
    R: np.ndarray,
    U: np.ndarray,
    noise: np.ndarray,
    noise_seed: int,
    Ts: float,
    truth: np.ndarray,
    truth_kind: int,
    nominal: np.ndarray,
    nominal_kind: int,
    out: np.ndarray,
    u_max: float,
) -> float:
    """Replay the kernel over the rows of X (8 states) and R; fill ``out`` (n, 20); return
    the largest |u_replay − u_stored|."""
    p, z, X, R, U = borrowed(p), borrowed(z), borrowed(X), borrowed(R), borrowed(U)
    noise, truth, nominal, out = borrowed(noise), borrowed(truth), borrowed(nominal), borrowed(out)
    xm = np.empty(8)
    r = np.empty(6)
    u = np.zeros(2)
    diag = np.zeros(N_DIAGNOSTICS)
    est = np.empty(N_ESTIMATES)
    worst = 0.0
    for k in range(out.shape[0]):
        for i in range(8):
            xm[i] = X[k, i]
        for i in range(4):
            if noise[i] > 0.0:
                xm[i] += noise[i] * counter_normal(noise_seed, k, i)
        for i in range(6):
            r[i] = R[k, i]
        probe(xm, r, z, p, est)
        f0, f1, g00, g01, g10, g11 = drift_and_gain_scalar_of(
            truth_kind, X[k, 0], X[k, 1], X[k, 2], X[k, 3], truth
        )
        _, _, n00, n01, n10, n11 = drift_and_gain_scalar_of(
            nominal_kind, X[k, 0], X[k, 1], X[k, 2], X[k, 3], nominal
        )
        kernel(k * Ts, Ts, xm, r, z, p, u, diag)
        row = (f0, f1, est[0], est[1], g00, g01, g10, g11, est[2], est[3], est[4], est[5])
        for i in range(12):
            out[k, i] = row[i]
        out[k, 12], out[k, 13], out[k, 14], out[k, 15] = n00, n01, n10, n11
        out[k, 16], out[k, 17], out[k, 18], out[k, 19] = est[6], est[7], est[8], est[9]
        u0 = min(u_max, max(-u_max, u[0]))  # the simulator's saturation
        u1 = min(u_max, max(-u_max, u[1]))
        worst = max(worst, abs(u0 - U[k, 0]), abs(u1 - U[k, 1]))
    return worst


def compile_replay() -> Any:
    """The replay, compiled (or loaded from numba's disk cache) on the first call.

    Compiled for its one signature only, as ``@njit(signature)`` would compile it
    (:func:`afsmc.lowlevel.compiled_for`), but when first needed rather than when this
    module is imported (:func:`study.run.backends.compile_in_parallel`).

    Returns
    -------
    Dispatcher
        The compiled replay (what :func:`learning_trace` calls).
    """
    return compiled_for(_replay, _REPLAY_SIGNATURE)


def learning_trace(
    controller: Controller,
    result: SimulationResult,
    x0: np.ndarray,
    settings: Any,
    plant: Any,
    plant_model: str = "paper",
    nominal: Any = NOMINAL,
    nominal_model: str = "paper",
) -> LearningTrace:
    """Replay ``result`` through ``controller`` and its probe (module docstring).

    Parameters
    ----------
    controller : Controller
        The run's controller; it must have an :attr:`~afsmc.controller.Controller.estimates`
        probe.
    result : SimulationResult
        The run (full-rate series, as :func:`study.sim.simulator.simulate` returns them).
    x0 : ndarray, shape (8,)
        The run's initial state (the controller's z(0) is built from it).
    settings : SimulationSettings
        The run's settings (Ts, noise).
    plant : PendulumParameters or ndarray
        The true plant's parameters: anything with ``as_array()`` (e.g.
        :class:`~afsmc.plant.PendulumParameters`) or the packed vector.
    plant_model : str
        The model the true plant's f and G are evaluated with, a key of
        :data:`~afsmc.plant_models.PLANT_MODELS` (default ``"paper"``).
    nominal : PendulumParameters or ndarray
        The nominal model's parameters, whose G₀ the mismatch ratio compares with (default
        :data:`~afsmc.plant.NOMINAL`), as ``plant``.
    nominal_model : str
        The nominal parameters' model, a key of :data:`~afsmc.plant_models.PLANT_MODELS`
        (default ``"paper"``).

    Returns
    -------
    LearningTrace
        The replay's series, one row per sample the run applied a control at.

    Raises
    ------
    ValueError
        If the controller has no probe.
    ReplayMismatchError
        If the replayed control differs from the stored one.
    """
    if controller.estimates is None:
        raise ValueError(f"{controller.name}: no estimate probe (Controller.estimates is None)")
    n = result.states.shape[0] - 1 if result.success else result.states.shape[0]
    further = result.further_states
    assert further is not None
    X = np.zeros((len(result.states), 8))  # the measured state as the kernel saw it, zero-padded
    X[:, :4] = result.states
    X[:, 4 : 4 + further.shape[1]] = further
    X = np.ascontiguousarray(X[:n])
    R = np.array(result.reference[:n], dtype=np.float64)  # the shared table is read-only
    U = np.ascontiguousarray(result.inputs[:n], dtype=np.float64)
    noise = np.array([settings.noise_q] * 2 + [settings.noise_qdot] * 2, dtype=np.float64)
    z = np.ascontiguousarray(controller.initial_state(np.asarray(x0, float)), dtype=np.float64)
    out = np.empty((n, 20))
    worst = compile_replay()(
        controller.kernel,
        controller.estimates,
        controller.parameters(),
        z,
        X,
        R,
        U,
        noise,
        int(settings.noise_seed),
        float(settings.Ts),
        _packed(plant),
        model_code("plant_model", plant_model),
        _packed(nominal),
        model_code("nominal_model", nominal_model),
        out,
        float(settings.u_max),
    )
    if not worst == 0.0:
        raise ReplayMismatchError(
            f"{controller.name}: the replay's u differs from the run's by {worst:.3g} N "
            "(the kernel is not a pure function of its inputs and state?)"
        )
    return LearningTrace(
        time=result.time[:n],
        f=out[:, 0:2],
        f_hat=out[:, 2:4],
        G=out[:, 4:8].reshape(n, 2, 2),
        G_hat=out[:, 8:12].reshape(n, 2, 2),
        G_nominal=out[:, 12:16].reshape(n, 2, 2),
        u=U,
        u_eq=out[:, 16:18],
        xi_norm2=out[:, 18:20],
    )


def _packed(parameters: Any) -> np.ndarray:
    """Parameters with ``as_array()`` or a packed vector, as a contiguous float64 vector."""
    values = parameters.as_array() if hasattr(parameters, "as_array") else parameters
    return np.ascontiguousarray(values, dtype=np.float64)


def no_learning_metrics() -> dict[str, float]:
    """Every learning column NaN (no probe, or a failed run).

    Returns
    -------
    dict
        :data:`LEARNING_COLUMNS` → NaN.
    """
    return dict.fromkeys(LEARNING_COLUMNS, math.nan)


def learning_metrics(trace: LearningTrace, tail_start: float | None = None) -> dict[str, float]:
    """The learning columns of one run (module docstring) from its replay.

    Parameters
    ----------
    trace : LearningTrace
        The run's replay (:func:`learning_trace`).
    tail_start : float, optional
        Start of the tail window, s (default: half the run).

    Returns
    -------
    dict
        :data:`LEARNING_COLUMNS` → value; a ratio with a zero denominator (an empty tail, f ≡ 0
        over the tail) is NaN (module docstring).
    """
    t = trace.time
    if len(t) < 2:
        return no_learning_metrics()
    start = t[-1] / 2 if tail_start is None else tail_start
    tail = int(np.searchsorted(t, start, side="left"))  # t ≥ start: a suffix of the samples

    def total(a: np.ndarray, b: np.ndarray | None = None) -> float:
        """Σ over the tail of a² (or (a − b)²), numpy's pairwise sum over the tail's copy."""
        part = a[tail:] if b is None else a[tail:] - b[tail:]
        return float(np.sum(part**2))

    gain_gap = total(trace.G, trace.G_nominal)
    gain_error = total(trace.G, trace.G_hat)
    gain_size = total(trace.G)
    equivalent = math.sqrt(total(trace.u_eq))
    hitting = math.sqrt(total(trace.u, trace.u_eq))
    xi = trace.xi_norm2
    return {
        "f_error_ratio": _root_ratio(total(trace.f, trace.f_hat), total(trace.f)),
        "gain_error_ratio": _root_ratio(gain_error, gain_size),
        "gain_mismatch_ratio": math.sqrt(gain_error / gain_gap)
        if gain_gap > _NO_MISMATCH * gain_size
        else math.nan,
        "learned_share": equivalent / (equivalent + hitting)
        if equivalent + hitting > 0
        else math.nan,
        "xi_f_min": float(np.min(xi[:, 0])),
        "xi_f_mean": float(np.mean(xi[:, 0])),
        "xi_g_min": float(np.min(xi[:, 1])),
        "xi_g_mean": float(np.mean(xi[:, 1])),
    }


def _root_ratio(numerator: float, denominator: float) -> float:
    """√(numerator / denominator); NaN for a zero denominator (an empty sum: undefined)."""
    return math.sqrt(numerator / denominator) if denominator > 0 else math.nan
