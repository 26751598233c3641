"""The compiled sampled-data loop: any controller at Ts with zero-order hold, RK4 plant.

The plant state has 8 entries, x = (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc): the pendulum angles
and rates, then the carriage position and speed, integrated for either plant model
(:mod:`afsmc.plant_models`: the paper's or the rigid rod) with
(m0 + m1) ẍc = u1 − m1 Ẍ, (m0 + m1) ÿc = u2 − m1 Ÿ (X, Y the pendulum's centre of mass
relative to the pivot in that model). The carriage does not act back on the angles.

At each sample t_k = k Ts the loop records the plant state, reads the reference (evaluated on
the whole time grid before the loop, once per process and grid), takes the measurement, calls
the controller's kernel with the measured 8-vector, saturates u, and then integrates the true
plant over [t_k, t_k+1) with ``substeps`` classical RK4 steps, u held and d(t) evaluated at
every stage. Measurement noise (``noise_q``, ``noise_qdot``) is added to the
angles and rates only; the carriage position and speed are measured exactly (an XY table's
encoders are far finer than a pendulum's angle sensing). A run fails when the state is not
finite, an angle passes π/2, the carriage leaves the track (|xc − xc(0)| or |yc − yc(0)| above
``track_limit``), the controller's gain estimate is singular, or u is not finite.
Controllers never integrate the plant, and the loop never knows which controller it runs: it
only calls ``kernel(t, dt, x, r, z, p, u, diag)``. The loop allocates nothing per sample and
holds no reference-counted array (its vectors live on its stack, its arguments are borrowed
views), so no sample pays numba's atomic reference counting. The loop is compiled for its one
signature on first use (:func:`compile_loop`), not when this module is imported.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from afsmc.controller import KERNEL_SIGNATURE, N_DIAGNOSTICS, N_STATES, STATUS_OK, Controller
from afsmc.hardware.actuator import IDEAL_ACTUATOR, Actuator, actuator_output
from afsmc.hardware.friction import NO_FRICTION, Friction, friction_torque
from afsmc.hardware.sensor import IDEAL_SENSOR, Sensor
from afsmc.lowlevel import (
    borrowed,
    cache_writable,
    compiled_for,
    function_addresses,
    function_maker,
    stack_buffer,
)
from afsmc.plant_models import state_acceleration_of
from afsmc.plants.contract import DERIVATIVE_SIGNATURE, Plant
from afsmc.plants.registry import get_plant
from afsmc.python_controller import running
from afsmc.signals.disturbances import Disturbance, disturbance_scalar
from afsmc.signals.random_signals import counter_normal
from afsmc.signals.reference import Reference, SinusoidalReference, sinusoid_table
from study.sim.result import FAILURE_CAUSES, FailureCause, SimulationResult

__all__ = [
    "SimulationSettings",
    "compile_loop",
    "loop_cache_writable",
    "plant_reference",
    "resolve_plant",
    "simulate",
]

_FELL = math.pi / 2
# the loop's failure codes, plain ints (numba freezes them) from study.sim.result.FailureCause
_NONFINITE_STATE = int(FailureCause.NONFINITE_STATE)
_FELL_CODE = int(FailureCause.FELL)
_SINGULAR_GAIN = int(FailureCause.SINGULAR_GAIN)
_NONFINITE_CONTROL = int(FailureCause.NONFINITE_CONTROL)
_OFF_TRACK = int(FailureCause.OFF_TRACK)
_NO_FRICTION = NO_FRICTION.as_array()  # read by no stage: its flag is off


@dataclass(frozen=True)
class SimulationSettings:
    """How to run the sampled-data loop.

    Parameters
    ----------
    T : float
        Duration, s (paper: 20).
    Ts : float
        Controller sample period, s (default 1 ms).
    substeps : int
        RK4 steps per sample (default 1: one RK4 step of Ts).
    u_max : float
        Actuator saturation |u_i| ≤ u_max, N (default ∞: none).
    noise_q, noise_qdot : float
        Standard deviations of additive Gaussian measurement noise on angles (rad) and rates
        (rad/s); default 0.
    noise_seed : int
        Seed of the measurement noise (a pure function of seed and sample index).
    track_limit : float
        Half-length of the carriage's track along each axis, m (default ∞: no track); leaving
        it is a failure with its own cause.
    """

    T: float = 20.0
    Ts: float = 1e-3
    substeps: int = 1
    u_max: float = math.inf
    noise_q: float = 0.0
    noise_qdot: float = 0.0
    noise_seed: int = 0
    track_limit: float = math.inf

    def __post_init__(self) -> None:
        for name in ("T", "Ts"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value > 0):
                raise ValueError(f"simulation.{name}: got {value!r}, expected a number > 0")
        if self.Ts > self.T:
            raise ValueError(f"simulation.Ts: got {self.Ts!r}, expected ≤ T = {self.T!r}")
        if not (isinstance(self.substeps, int) and not isinstance(self.substeps, bool)) or (
            self.substeps < 1
        ):
            raise ValueError(f"simulation.substeps: got {self.substeps!r}, expected an int ≥ 1")
        if not (_is_number(self.u_max) and self.u_max > 0):
            raise ValueError(f"simulation.u_max: got {self.u_max!r}, expected a number > 0")
        for name in ("noise_q", "noise_qdot"):
            value = getattr(self, name)
            if not (_is_number(value) and math.isfinite(value) and value >= 0):
                raise ValueError(f"simulation.{name}: got {value!r}, expected a number ≥ 0")
        if isinstance(self.noise_seed, bool) or not (
            isinstance(self.noise_seed, int) and self.noise_seed >= 0
        ):
            raise ValueError(f"simulation.noise_seed: got {self.noise_seed!r}, expected int ≥ 0")
        if not (_is_number(self.track_limit) and self.track_limit > 0):
            raise ValueError(
                f"simulation.track_limit: got {self.track_limit!r}, expected a number > 0 (m)"
            )

    @property
    def n_steps(self) -> int:
        """Number of sample intervals, round(T / Ts)."""
        return round(self.T / self.Ts)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@numba.njit(cache=True, inline="always")
def _derivative(
    x0: float,
    x1: float,
    x2: float,
    x3: float,
    x6: float,
    x7: float,
    u0: float,
    u1: float,
    d0: float,
    d1: float,
    plant: np.ndarray,
    kind: int,
    frictional: bool,
    friction: np.ndarray,
) -> tuple:
    """ẋ of the 8 states; the carriage position does not enter (translation invariance).

    With ``frictional``, the joint friction τ_f(q̇) of the packed ``friction`` (b1, b2, c1,
    c2, w, b_c, c_c) (:mod:`afsmc.hardware.friction`) adds to d, a generalised force on the
    coordinates, and the carriage friction F_f(ẋc, ẏc) to u, the force on the carriage (zero
    coefficients add exactly 0); without it the arithmetic is that of the frictionless loop,
    bit for bit.
    """
    if frictional:
        w = friction[4]
        d0 = d0 + friction_torque(x2, friction[0], friction[2], w)
        d1 = d1 + friction_torque(x3, friction[1], friction[3], w)
        u0 = u0 + friction_torque(x6, friction[5], friction[6], w)
        u1 = u1 + friction_torque(x7, friction[5], friction[6], w)
    a1, a2, ax, ay = state_acceleration_of(kind, x0, x1, x2, x3, u0, u1, d0, d1, plant)
    return x2, x3, a1, a2, x6, x7, ax, ay


@numba.njit(cache=True, inline="always")
def _rk4(
    x: np.ndarray,
    u: np.ndarray,
    t: float,
    h: float,
    plant: np.ndarray,
    kind: int,
    d_kind: int,
    d_p: np.ndarray,
) -> None:
    """One classical RK4 step of the 8 plant states, in place, u held, d(t) at every stage.

    d is evaluated once per distinct stage time (t, t + h/2, t + h). The angle states'
    arithmetic is that of the 4-state loop before the carriage was added (the carriage does
    not feed back into the angles), so their results are bit-identical.
    """
    da0, da1, dm0, dm1, de0, de1 = _stage_disturbances(t, h, d_kind, d_p)
    u0, u1 = u[0], u[1]
    _rk4_given(
        x, u0, u1, u0, u1, u0, u1, h, plant, kind, da0, da1, dm0, dm1, de0, de1, False, _NO_FRICTION
    )


@numba.njit(cache=True, inline="always")
def _stage_disturbances(
    t: float, h: float, d_kind: int, d_p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """d at an RK4 step's three distinct stage times t, t + h/2, t + h (as :func:`_rk4` uses)."""
    hh = 0.5 * h
    da0, da1 = disturbance_scalar(t, d_kind, d_p)
    dm0, dm1 = disturbance_scalar(t + hh, d_kind, d_p)
    de0, de1 = disturbance_scalar(t + h, d_kind, d_p)
    return da0, da1, dm0, dm1, de0, de1


@numba.njit(cache=True, inline="always")
def _rk4_given(
    x: np.ndarray,
    ua0: float,
    ua1: float,
    um0: float,
    um1: float,
    ue0: float,
    ue1: float,
    h: float,
    plant: np.ndarray,
    kind: int,
    da0: float,
    da1: float,
    dm0: float,
    dm1: float,
    de0: float,
    de1: float,
    frictional: bool,
    friction: np.ndarray,
) -> None:
    """:func:`_rk4` with the stage inputs and disturbances given, and friction when
    ``frictional`` (:func:`_derivative`).

    The inputs at the stage times t, t + h/2 and t + h are (ua0, ua1), (um0, um1) and
    (ue0, ue1): the held command three times for an ideal actuator, the actuator's output
    at those times for a real one (:func:`afsmc.hardware.actuator.actuator_output`). The
    disturbances are likewise (from :func:`_stage_disturbances`).
    """
    hh = 0.5 * h
    a0, a1, a2, a3, a6, a7, a8, a9 = _derivative(
        x[0], x[1], x[2], x[3], x[6], x[7], ua0, ua1, da0, da1, plant, kind, frictional, friction
    )
    b0, b1, b2, b3, b6, b7, b8, b9 = _derivative(
        x[0] + hh * a0,
        x[1] + hh * a1,
        x[2] + hh * a2,
        x[3] + hh * a3,
        x[6] + hh * a8,
        x[7] + hh * a9,
        um0,
        um1,
        dm0,
        dm1,
        plant,
        kind,
        frictional,
        friction,
    )
    c0, c1, c2, c3, c6, c7, c8, c9 = _derivative(
        x[0] + hh * b0,
        x[1] + hh * b1,
        x[2] + hh * b2,
        x[3] + hh * b3,
        x[6] + hh * b8,
        x[7] + hh * b9,
        um0,
        um1,
        dm0,
        dm1,
        plant,
        kind,
        frictional,
        friction,
    )
    e0, e1, e2, e3, e6, e7, e8, e9 = _derivative(
        x[0] + h * c0,
        x[1] + h * c1,
        x[2] + h * c2,
        x[3] + h * c3,
        x[6] + h * c8,
        x[7] + h * c9,
        ue0,
        ue1,
        de0,
        de1,
        plant,
        kind,
        frictional,
        friction,
    )
    w = h / 6.0
    x[0] += w * (a0 + 2.0 * b0 + 2.0 * c0 + e0)
    x[1] += w * (a1 + 2.0 * b1 + 2.0 * c1 + e1)
    x[2] += w * (a2 + 2.0 * b2 + 2.0 * c2 + e2)
    x[3] += w * (a3 + 2.0 * b3 + 2.0 * c3 + e3)
    x[4] += w * (a6 + 2.0 * b6 + 2.0 * c6 + e6)
    x[5] += w * (a7 + 2.0 * b7 + 2.0 * c7 + e7)
    x[6] += w * (a8 + 2.0 * b8 + 2.0 * c8 + e8)
    x[7] += w * (a9 + 2.0 * b9 + 2.0 * c9 + e9)


@numba.njit(cache=True)
def _stage_disturbance_table(
    d_kind: int, d_p: np.ndarray, Ts: float, n_steps: int, substeps: int
) -> np.ndarray:
    """Every stage disturbance one run of :func:`_run` evaluates, at the same float times.

    Row k, substep j holds :func:`_stage_disturbances` at t = k Ts + j h (h = Ts / substeps),
    the arguments the loop computes, so a run that reads the table is bit-identical to one
    that evaluates d itself. Row k, substep 0's first pair is d(k Ts), the recorded sample.
    """
    h = Ts / substeps
    table = np.empty((n_steps + 1, substeps, 6))
    for k in range(n_steps + 1):
        t = k * Ts
        for j in range(substeps):
            values = _stage_disturbances(t + j * h, h, d_kind, d_p)
            for i in range(6):
                table[k, j, i] = values[i]
    return table


@numba.njit(cache=True)
def _rk4_plugin(
    derivative: Any,
    x: np.ndarray,
    ua0: float,
    ua1: float,
    um0: float,
    um1: float,
    ue0: float,
    ue1: float,
    h: float,
    plant: np.ndarray,
    n: int,
    work: np.ndarray,
    da0: float,
    da1: float,
    dm0: float,
    dm1: float,
    de0: float,
    de1: float,
    frictional: bool,
    friction: np.ndarray,
) -> None:
    """One classical RK4 step of a plugin plant's n states through its compiled derivative.

    ``work`` is scratch of shape (7, MAX_STATES): the stage state, four slopes, d and u. The
    stage inputs are given as for :func:`_rk4_given`. With ``frictional``, each stage's d is
    the disturbance plus the joint friction τ_f of the stage state's rates
    (:func:`_with_friction`); without it, d is the disturbance as before.
    """
    xs, k1, k2, k3, k4, d, u = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    hh = 0.5 * h
    d[0], d[1] = da0, da1
    u[0], u[1] = ua0, ua1
    if frictional:
        _with_friction(d, x, friction)
    derivative(x, u, d, plant, k1)
    for i in range(n):
        xs[i] = x[i] + hh * k1[i]
    d[0], d[1] = dm0, dm1
    u[0], u[1] = um0, um1
    if frictional:
        _with_friction(d, xs, friction)
    derivative(xs, u, d, plant, k2)
    for i in range(n):
        xs[i] = x[i] + hh * k2[i]
    d[0], d[1] = dm0, dm1
    if frictional:
        _with_friction(d, xs, friction)
    derivative(xs, u, d, plant, k3)
    for i in range(n):
        xs[i] = x[i] + h * k3[i]
    d[0], d[1] = de0, de1
    u[0], u[1] = ue0, ue1
    if frictional:
        _with_friction(d, xs, friction)
    derivative(xs, u, d, plant, k4)
    w = h / 6.0
    for i in range(n):
        x[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@numba.njit(cache=True, inline="always")
def _with_friction(d: np.ndarray, x: np.ndarray, friction: np.ndarray) -> None:
    """d += τ_f(q̇) in place, q̇ = (x[2], x[3]) (the contract's rates), friction packed."""
    w = friction[4]
    d[0] += friction_torque(x[2], friction[0], friction[2], w)
    d[1] += friction_torque(x[3], friction[1], friction[3], w)


_vec = numba.types.float64[::1]
_ivec = numba.types.int64[::1]
_mat = numba.types.float64[:, ::1]
_cube = numba.types.float64[:, :, ::1]
_int = numba.types.int64
_float = numba.types.float64
_addresses = numba.types.UniTuple(_int, 3)
_RUN_SIGNATURE = numba.types.Tuple((_mat, _mat, _mat, _mat, _mat, _int, _int))(
    _addresses,
    _addresses,
    _vec,
    _vec,
    _vec,
    _int,
    _vec,
    _vec,
    _vec,
    _ivec,
    _ivec,
    _ivec,
    _ivec,
    _int,
    _vec,
    _mat,
    _float,
    _int,
    _int,
    _float,
    _vec,
    _int,
    _float,
    _cube,
    _mat,
    numba.types.boolean,
    _vec,
    numba.types.boolean,
    _vec,
    _ivec,
    _ivec,
    numba.types.boolean,
    _vec,
)


_kernel_from = function_maker(KERNEL_SIGNATURE)
_derivative_from = function_maker(DERIVATIVE_SIGNATURE)


@numba.njit(cache=True)  # for _RUN_SIGNATURE alone, on first use: compile_loop
def _run(
    kernel_at: tuple[int, int, int],
    derivative_at: tuple[int, int, int],
    p: np.ndarray,
    z: np.ndarray,
    plant: np.ndarray,
    kind: int,
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    bounded: np.ndarray,
    track: np.ndarray,
    measured: np.ndarray,
    noisy: np.ndarray,
    d_kind: int,
    d_p: np.ndarray,
    ref_table: np.ndarray,
    Ts: float,
    n_steps: int,
    substeps: int,
    u_max: float,
    noise: np.ndarray,
    noise_seed: int,
    track_limit: float,
    d_table: np.ndarray,
    noise_table: np.ndarray,
    frictional: bool,
    friction: np.ndarray,
    sensed: bool,
    sensor: np.ndarray,
    angles: np.ndarray,
    rates: np.ndarray,
    actuated: bool,
    actuator: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, int]:
    # Everything is allocated here, before the loop; the loop itself writes element by
    # element and allocates nothing (no slices, no array temporaries). The reference comes
    # evaluated, one row per sample (:func:`_reference_table`): it is the recorded one.
    # No array the loop touches is reference-counted: the arguments become borrowed views
    # (the caller holds them) and the per-sample vectors live on this function's stack, so
    # that neither the inlined plant and disturbance code nor the kernel call pays an atomic
    # increment and decrement (a full memory barrier) per use: about 100 ns a sample.
    # A built-in plant (kind ≥ 0) is inlined through :func:`_rk4_given`; a plugin's
    # (kind < 0) is integrated through its compiled ``derivative``. ``frictional`` adds the
    # joint friction of the packed ``friction`` (:mod:`afsmc.hardware.friction`) to d at every
    # stage; off (no friction), every stage performs the frictionless arithmetic. ``sensed`` reads
    # the measurement through the sensor model (:mod:`afsmc.hardware.sensor`: delay from the
    # recorded states, noise, quantisation of the ``angles``, the filtered-difference estimate of
    # the ``rates``), packed (m, φ, Δ, α, estimated); ``actuated`` makes the force the plant feels
    # the state of the actuator (:mod:`afsmc.hardware.actuator`), packed (τ, R), evaluated exactly
    # at every RK4 stage and recorded in A. Off, both paths are the ideal ones, bit for bit.
    # The kernel and the derivative come as their addresses, looked up once per process
    # (:func:`afsmc.lowlevel.function_addresses`) instead of at every call, rebuilt here.
    kernel = _kernel_from(kernel_at[0], kernel_at[1], kernel_at[2])
    derivative = _derivative_from(derivative_at[0], derivative_at[1], derivative_at[2])
    plant, d_p, ref_table = borrowed(plant), borrowed(d_p), borrowed(ref_table)
    friction, sensor, actuator = borrowed(friction), borrowed(sensor), borrowed(actuator)
    angles, rates = borrowed(angles), borrowed(rates)
    noise, d_table, x0 = borrowed(noise), borrowed(d_table), borrowed(x0)
    noise_table = borrowed(noise_table)
    lower, upper, bounded = borrowed(lower), borrowed(upper), borrowed(bounded)
    track, measured, noisy = borrowed(track), borrowed(measured), borrowed(noisy)
    z, p = borrowed(z), borrowed(p)
    n_x = x0.shape[0]
    n = n_steps + 1
    X = np.empty((n, N_STATES))  # every buffer state (0 past the plant's): constant trip counts
    U = np.zeros((n, 2))
    D = np.empty((n, 2))
    DG = np.full((n, 4), np.nan)
    A = np.empty((n if actuated else 0, 2))  # the applied force at the samples
    x = stack_buffer(N_STATES)
    previous = stack_buffer(N_STATES)  # the rate estimate's last measured angles
    estimate = stack_buffer(N_STATES)  # and its rates
    v = stack_buffer(2)  # the actuator's state
    xm = stack_buffer(N_STATES)
    r = stack_buffer(6)
    u = stack_buffer(2)
    diag = stack_buffer(4)
    work = np.zeros((7, N_STATES))
    for i in range(N_STATES):
        x[i] = x0[i] if i < n_x else 0.0
        xm[i] = 0.0
    u[0] = u[1] = 0.0
    v[0] = v[1] = 0.0
    for i in range(N_STATES):
        previous[i] = estimate[i] = 0.0
    for i in range(4):
        diag[i] = 0.0
    delay_whole, delay_fraction = int(sensor[0]), sensor[1]
    quantum, alpha, estimating = sensor[2], sensor[3], sensor[4] != 0.0
    tau, slew_rate = actuator[0], actuator[1]
    n_angles = angles.shape[0]
    h = Ts / substeps
    status = 0
    last = n_steps
    tabled = d_table.shape[0] > 0  # the stage disturbances, computed once for many runs
    noise_tabled = noise_table.shape[0] > 0  # the standard normals, likewise
    n_track = track.shape[0]
    n_bounded = bounded.shape[0]  # the states with a finite bound (the pendulum: its angles)
    n_noisy = noisy.shape[0]
    every_measured = True  # ``measured`` has an entry per buffer state (0 past the plant's)
    for i in range(N_STATES):
        every_measured = every_measured and (measured[i] != 0 or i >= n_x)
    for k in range(n):
        t = k * Ts
        finite = True
        for i in range(N_STATES):
            X[k, i] = x[i]
            finite = finite and math.isfinite(x[i])
        if actuated:
            A[k, 0], A[k, 1] = v[0], v[1]
        for i in range(6):
            r[i] = ref_table[k, i]
        if tabled:
            D[k, 0], D[k, 1] = d_table[k, 0, 0], d_table[k, 0, 1]
        else:
            D[k, 0], D[k, 1] = disturbance_scalar(t, d_kind, d_p)
        if not finite:
            status, last = _NONFINITE_STATE, k
            break
        beyond = False
        for j in range(n_bounded):
            i = bounded[j]
            beyond = beyond or x[i] < lower[i] or x[i] > upper[i]
        if beyond:
            status, last = _FELL_CODE, k
            break
        off = False
        for j in range(n_track):
            off = off or abs(x[track[j]] - x0[track[j]]) > track_limit
        if off:
            status, last = _OFF_TRACK, k
            break
        if sensed:  # the state δ = (m + φ) Ts ago, from the recorded samples (x(0) before 0)
            k1 = max(k - delay_whole, 0)
            k2 = max(k1 - 1, 0)
            for i in range(N_STATES):
                seen = X[k1, i]
                if delay_fraction != 0.0:
                    seen = (1.0 - delay_fraction) * X[k1, i] + delay_fraction * X[k2, i]
                xm[i] = seen if every_measured or measured[i] != 0 else 0.0
        else:
            for i in range(N_STATES):
                xm[i] = x[i] if every_measured or measured[i] != 0 else 0.0
        for j in range(n_noisy):  # the measured states with noise (the pendulum's angles, rates)
            i = noisy[j]
            if noise_tabled:
                xm[i] += noise[i] * noise_table[k, i]
            else:
                xm[i] += noise[i] * counter_normal(noise_seed, k, i)
        if sensed:
            if quantum > 0.0:  # the encoder's grid, the nearest count (halves up)
                for j in range(n_angles):
                    i = angles[j]
                    xm[i] = quantum * math.floor(xm[i] / quantum + 0.5)
            if estimating:  # the filtered backward difference replaces the rates
                for j in range(n_angles):
                    i = angles[j]
                    if k == 0:
                        previous[j] = xm[i]
                    difference = (xm[i] - previous[j]) / Ts
                    estimate[j] += alpha * (difference - estimate[j])
                    previous[j] = xm[i]
                    xm[rates[j]] = estimate[j]
        code = kernel(t, Ts, xm, r, z, p, u, diag)
        for i in range(2):
            if u[i] > u_max:
                u[i] = u_max
            elif u[i] < -u_max:
                u[i] = -u_max
            U[k, i] = u[i]
        for i in range(4):
            DG[k, i] = diag[i]
        if code != 0:
            status, last = _SINGULAR_GAIN, k
            break
        if not (math.isfinite(u[0]) and math.isfinite(u[1])):
            status, last = _NONFINITE_CONTROL, k
            break
        if k == n_steps:
            break
        for j in range(substeps):
            ua0, ua1 = u[0], u[1]  # the stage inputs: the held command, or the actuator's output
            um0, um1, ue0, ue1 = ua0, ua1, ua0, ua1
            if actuated:
                ua0, ua1 = v[0], v[1]
                hh = 0.5 * h
                um0 = actuator_output(v[0], u[0], tau, slew_rate, hh)
                um1 = actuator_output(v[1], u[1], tau, slew_rate, hh)
                ue0 = actuator_output(v[0], u[0], tau, slew_rate, h)
                ue1 = actuator_output(v[1], u[1], tau, slew_rate, h)
                v[0], v[1] = ue0, ue1
            if tabled:
                da0, da1 = d_table[k, j, 0], d_table[k, j, 1]
                dm0, dm1 = d_table[k, j, 2], d_table[k, j, 3]
                de0, de1 = d_table[k, j, 4], d_table[k, j, 5]
            else:
                da0, da1, dm0, dm1, de0, de1 = _stage_disturbances(t + j * h, h, d_kind, d_p)
            if kind >= 0:
                # one call site: the plant is compiled into the loop once, not once per branch
                _rk4_given(
                    x,
                    ua0,
                    ua1,
                    um0,
                    um1,
                    ue0,
                    ue1,
                    h,
                    plant,
                    kind,
                    da0,
                    da1,
                    dm0,
                    dm1,
                    de0,
                    de1,
                    frictional,
                    friction,
                )
            else:
                _rk4_plugin(
                    derivative,
                    x,
                    ua0,
                    ua1,
                    um0,
                    um1,
                    ue0,
                    ue1,
                    h,
                    plant,
                    n_x,
                    work,
                    da0,
                    da1,
                    dm0,
                    dm1,
                    de0,
                    de1,
                    frictional,
                    friction,
                )
    m = last + 1
    # the caller keeps the plant's columns
    return X[:m], U[:m], D[:m], DG[:m], A[: min(m, A.shape[0])], status, last


_reference_table = sinusoid_table
"""The paper-style reference at every sample t_k = k Ts, k ≤ n_steps, as :func:`_run` reads it
(:func:`afsmc.signals.reference.sinusoid_table`; kept under this name for the benchmarks)."""


_NO_TABLE = np.empty((0, 1, 6))
_TABLE_LIMIT = 250_000
"""Largest n_steps × substeps whose stage disturbances are kept (12 MB); longer runs evaluate."""


@numba.njit(cache=True)
def _noise_table(noise_seed: int, n_steps: int, width: int) -> np.ndarray:
    """The standard normals of the measurement noise at every sample, as :func:`_run` draws
    them (:func:`afsmc.signals.random_signals.counter_normal` of seed, sample and state index)."""
    table = np.empty((n_steps + 1, width))
    for k in range(n_steps + 1):
        for i in range(width):
            table[k, i] = counter_normal(noise_seed, k, i)
    return table


_NO_NOISE = np.empty((0, 4))


def _noise_samples(settings: SimulationSettings, noise: np.ndarray) -> np.ndarray:
    """The measurement noise's normals for this run, shared by the runs with its seed.

    One Box–Muller draw (a logarithm, a square root, a cosine) per noisy state a sample, the
    same for every run with this seed and grid: computed once per process (a study has a seed
    per noise level), or drawn in the loop for grids longer than :data:`_TABLE_LIMIT` samples.
    The table's width is the last noisy state's index + 1 (4 for the pendulum's angles and
    rates).
    """
    noisy = np.flatnonzero(noise > 0)
    if len(noisy) == 0 or settings.n_steps > _TABLE_LIMIT:
        return _NO_NOISE
    return _cached_noise(int(settings.noise_seed), int(settings.n_steps), int(noisy[-1]) + 1)


@functools.lru_cache(maxsize=4)
def _cached_noise(noise_seed: int, n_steps: int, width: int) -> np.ndarray:
    return _noise_table(noise_seed, n_steps, width)


def _reference_samples(reference: Reference, settings: SimulationSettings) -> np.ndarray:
    """The reference at every sample of this run's grid, shared by the runs of a process.

    A few sines and cosines a sample, the same for every run of a study on one grid: computed
    once per process and grid (:meth:`~afsmc.signals.reference.SinusoidalReference.samples`, cached
    by the reference's type and packed numbers), or per run for grids longer than
    :data:`_TABLE_LIMIT` samples. Every run's ``reference`` is a read-only view of it.
    """
    Ts, n_steps = float(settings.Ts), int(settings.n_steps)
    if n_steps > _TABLE_LIMIT:
        return reference.samples(Ts, n_steps)
    return _cached_reference(_ReferenceKey(reference), Ts, n_steps)


class _ReferenceKey:
    """A reference as a cache key: equal when of one type with the same packed bytes."""

    __slots__ = ("key", "reference")

    def __init__(self, reference: Reference) -> None:
        self.reference = reference
        self.key = (type(reference), reference.as_array().tobytes())

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _ReferenceKey) and self.key == other.key


@functools.lru_cache(maxsize=4)
def _cached_reference(reference: _ReferenceKey, Ts: float, n_steps: int) -> np.ndarray:
    return reference.reference.samples(Ts, n_steps)


def _disturbance_table(disturbance: Disturbance, settings: SimulationSettings) -> np.ndarray:
    """The noise disturbance's stage values for this run's time grid, shared by every run.

    A band-limited noise costs 2 × components sines per evaluation, three evaluations per RK4
    step: evaluated once per process and grid and reused (:func:`_stage_disturbance_table`),
    it is a table read. The other kinds cost a few flops and are evaluated in the loop.
    """
    if disturbance.kind != "noise" or settings.n_steps * settings.substeps > _TABLE_LIMIT:
        return _NO_TABLE
    return _cached_table(
        disturbance.as_array().tobytes(),
        disturbance.code,
        float(settings.Ts),
        int(settings.n_steps),
        int(settings.substeps),
    )


@functools.lru_cache(maxsize=4)
def _cached_table(packed: bytes, code: int, Ts: float, n_steps: int, substeps: int) -> np.ndarray:
    return _stage_disturbance_table(code, np.frombuffer(packed), Ts, n_steps, substeps)


def _true_parameters(plant: Any, model: Plant) -> np.ndarray:
    """The packed true parameters: ``None`` → the plant's nominal; an object with
    ``as_array()`` (e.g. :class:`~afsmc.plant.PendulumParameters`) or an array → as given."""
    if plant is None:
        return model.packed()
    values = plant.as_array() if hasattr(plant, "as_array") else plant
    packed = np.ascontiguousarray(values, dtype=np.float64)
    if packed.ndim != 1 or not np.all(np.isfinite(packed)):
        raise ValueError(f"plant: got {plant!r}, expected the packed parameters of {model.name!r}")
    return packed


def resolve_plant(plant_model: str | Plant) -> Plant:
    """The :class:`~afsmc.plants.contract.Plant` named ``plant_model`` (or ``plant_model`` itself).

    Parameters
    ----------
    plant_model : str or Plant
        A registered plant name (``"paper"``, ``"rigid"``, ``"arm"`` or a plugin's), or a
        :class:`~afsmc.plants.contract.Plant`, returned as it is.

    Returns
    -------
    Plant
        The plant (:func:`afsmc.plants.registry.get_plant` of the name).

    Raises
    ------
    ValueError
        If no plant of that name is registered (the message names the known ones).
    PlantLoadError
        If the plant of that name is registered but its entry point fails to load
        (:func:`~afsmc.plants.registry.get_plant`'s, passed through: the name is not wrong).
    """
    if isinstance(plant_model, Plant):
        return plant_model
    try:
        return get_plant(plant_model)
    except KeyError as exc:
        raise ValueError(f"simulate.plant_model: {exc.args[0]}") from None


def compile_loop() -> Any:
    """The simulation loop, compiled (or loaded from numba's disk cache) on the first call.

    The loop is compiled for its one signature only, as ``@njit(signature)`` would compile
    it (:func:`afsmc.lowlevel.compiled_for`), but when first needed rather than when this
    module is imported: a warm-up can compile it alongside the kernels
    (:func:`study.run.backends.compile_in_parallel`).

    Returns
    -------
    Dispatcher
        The compiled loop (what :func:`simulate` calls).
    """
    return compiled_for(_run, _RUN_SIGNATURE)


def loop_cache_writable() -> bool:
    """Whether numba can write the simulation loop to its disk cache now.

    Returns
    -------
    bool
        :func:`afsmc.lowlevel.cache_writable` of the loop: False when its cache folder does not
        accept a new file (another process could not hand the compiled loop over to this one).
    """
    return cache_writable(_run)


def simulate(
    controller: Controller,
    plant: Any = None,
    x0: Any = None,
    *,
    settings: SimulationSettings | None = None,
    disturbance: Disturbance | None = None,
    reference: Reference | None = None,
    plant_model: str | Plant = "paper",
    meta: dict[str, Any] | None = None,
    friction: Friction | None = None,
    actuator: Actuator | None = None,
    sensor: Sensor | None = None,
) -> SimulationResult:
    """Simulate the sampled-data closed loop of ``controller`` on the true ``plant``.

    Parameters
    ----------
    controller : Controller
        Any registered controller (it carries its own nominal model, if it uses one).
    plant : PendulumParameters, ArmParameters or ndarray, optional
        The true plant's parameters (an object with ``as_array()``, or the packed vector);
        default the nominal of ``plant_model``. A mass mismatch is a plant different from the
        controller's nominal.
    x0 : array_like, optional
        Initial state: the first four values (q1, q2, q̇1, q̇2), further states at 0, or all of
        the plant's states; default the plant's (the paper's (0.2, 0.2, 0, 0) for the pendulum).
    settings : SimulationSettings, optional
        Duration, sample time, RK4 sub-steps, saturation, measurement noise, track limit.
    disturbance : Disturbance, optional
        Torque disturbance d(t) on the two coordinates (default none).
    reference : SinusoidalReference or MultisineReference, optional
        Reference (default: the plant's; the paper's printed one for the pendulum).
    plant_model : str or Plant
        The plant (a registered name: ``"paper"``, ``"rigid"``, ``"arm"`` or a plugin's, or a
        :class:`~afsmc.plants.contract.Plant`).
    meta : dict, optional
        Extra description copied into the result.
    friction : Friction, optional
        Joint friction τ_f(q̇) on the two coordinates (:mod:`afsmc.hardware.friction`), added to d at
        every RK4 stage from the true state, and the carriage friction on a plant with a
        carriage; default none (the frictionless arithmetic).
    actuator : Actuator, optional
        The drive between the command and the plant (:mod:`afsmc.hardware.actuator`): a first-order
        lag with a rate limit whose output the plant feels, recorded as the result's
        ``applied``; default the ideal actuator (the plant feels the held command).
    sensor : Sensor, optional
        Measurement delay, encoder quantisation of the angles and a filtered-difference rate
        estimate (:mod:`afsmc.hardware.sensor`); default the ideal sensor.

    Returns
    -------
    SimulationResult
        Never raises on divergence: ``success`` is False with ``t_fail`` and ``cause``.

    Raises
    ------
    ValueError
        If ``x0`` has the wrong shape or is not finite, ``plant_model`` is unknown, the
        carriage has friction on a plant without one, or the sensor quantises or estimates
        on a plant without as many angles as rates.
    """
    settings = settings if settings is not None else SimulationSettings()
    disturbance = disturbance if disturbance is not None else Disturbance()
    friction = friction if friction is not None else NO_FRICTION
    actuator = actuator if actuator is not None else IDEAL_ACTUATOR
    sensor = sensor if sensor is not None else IDEAL_SENSOR
    model = resolve_plant(plant_model)
    channels = model.noise_channels()
    angles = np.array([i for i, c in enumerate(channels) if c == 1], dtype=np.int64)
    rates = np.array([i for i, c in enumerate(channels) if c == 2], dtype=np.int64)
    if sensor.active and (sensor.counts or sensor.estimated) and len(angles) != len(rates):
        raise ValueError(
            f"simulate.sensor: got {sensor.label!r}, expected an ideal sensor on {model.name!r} "
            f"(it quantises angles and estimates rates; the plant has {len(angles)} angles "
            f"and {len(rates)} rates)"
        )
    if friction.on_carriage and (not model.track_states or model.model_code is None):
        raise ValueError(
            f"simulate.friction: got carriage friction {friction.label!r}, expected none on "
            f"{model.name!r} (it has no carriage)"
        )
    reference = reference if reference is not None else plant_reference(model)
    x0_arr = model.initial_state(model.x0 if x0 is None else x0)
    packed = _true_parameters(plant, model)
    kind = -1 if model.model_code is None else int(model.model_code)
    z = np.ascontiguousarray(controller.initial_state(_padded(x0_arr)), dtype=np.float64)
    levels = (0.0, float(settings.noise_q), float(settings.noise_qdot))
    noise = np.array([levels[c] for c in model.noise_channels()], dtype=np.float64)
    measured = np.zeros(N_STATES, dtype=np.int64)
    measured[: model.n_states] = [int(s.measured) for s in model.states]
    track = np.array(model.track_states, dtype=np.int64)
    bounded = np.array(
        [
            i
            for i, (lo, hi) in enumerate(zip(model.lower, model.upper, strict=True))
            if math.isfinite(lo) or math.isfinite(hi)
        ],
        dtype=np.int64,
    )
    start = time.perf_counter()
    ref_table = _reference_samples(reference, settings)
    with running(controller):  # a PythonController's kernel calls back its step
        X, U, D, DG, A, status, last = compile_loop()(
            function_addresses(controller.kernel, KERNEL_SIGNATURE),
            function_addresses(model.derivative, DERIVATIVE_SIGNATURE),
            controller.parameters(),
            z,
            packed,
            kind,
            x0_arr,
            np.array(model.lower, dtype=np.float64),
            np.array(model.upper, dtype=np.float64),
            bounded,
            track,
            measured,
            np.flatnonzero((noise > 0) & (measured[: len(noise)] != 0)).astype(np.int64),
            disturbance.code,
            disturbance.as_array(),
            ref_table,
            float(settings.Ts),
            settings.n_steps,
            settings.substeps,
            float(settings.u_max),
            noise,
            settings.noise_seed,
            float(settings.track_limit),
            _disturbance_table(disturbance, settings),
            _noise_samples(settings, noise),
            friction.active,
            friction.as_array(),
            sensor.active,
            sensor.as_array(float(settings.Ts)),
            angles,
            rates,
            actuator.active,
            actuator.as_array(),
        )
    wall = time.perf_counter() - start
    R = ref_table[: X.shape[0]].view()
    R.flags.writeable = False  # shared by the runs on this grid: nobody may write into it
    t = np.arange(X.shape[0]) * settings.Ts
    success = status == STATUS_OK
    cause = model.limit_cause if status == _FELL_CODE else FAILURE_CAUSES[int(status)]
    t_fail = float("nan") if success else float(last * settings.Ts)
    message = "" if success else f"{cause} at t = {t_fail:.3f} s"
    assert DG.shape[1] == N_DIAGNOSTICS
    return SimulationResult(
        time=t,
        states=X[:, 0:4],
        inputs=U,
        reference=R,
        disturbance=D,
        sliding=DG[:, 0:2],
        adaptation=DG[:, 2:4],
        success=success,
        message=message,
        t_fail=t_fail,
        cause=cause,
        wall_time=wall,
        meta={"controller": controller.name, "plant_model": model.name, **(meta or {})},
        carriage=X[:, 4:8] if model.track_states else None,
        further_states=X[:, 4 : model.n_states],
        further_names=tuple(s.name for s in model.further_states),
        applied=A if actuator.active else None,
    )


def _padded(x0: np.ndarray) -> np.ndarray:
    """x0 as the controller sees it: :data:`~afsmc.controller.N_STATES` entries, zeros after."""
    out = np.zeros(N_STATES)
    out[: len(x0)] = x0
    return out


def plant_reference(model: Plant) -> SinusoidalReference:
    """The plant's default reference (:attr:`~afsmc.plants.contract.Plant.reference`).

    Parameters
    ----------
    model : Plant
        The plant, whose ``reference`` mapping gives a sinusoid per output (``amplitude``,
        ``omega``, ``phase``, ``offset``: two numbers each).

    Returns
    -------
    SinusoidalReference
        y_d,i(t) = A_i sin(ω_i t + φ_i) + c_i with the plant's numbers (the ones it does not
        give at their :class:`~afsmc.signals.reference.SinusoidalReference` defaults).
    """
    ref = {k: (float(v[0]), float(v[1])) for k, v in model.reference.items()}
    return SinusoidalReference(**ref)
