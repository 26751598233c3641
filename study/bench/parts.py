"""``afsmc-study bench --parts``: where one AFSMC sample spends its time.

Each piece of the compiled sample (memberships, normalised memberships and ξ, the six
estimates, the projected updates with the drift norms, the guard's shortcut, the plant's RK4
step) is called 20,000 times inside a compiled loop, in isolation, and timed in CPU seconds
(minimum of several repetitions, so the figure is the piece's own cost, not a neighbour's
interference); then the whole kernel, the kernel with the adaptive laws off (the difference
is what the update pass costs inside the kernel, where it competes with the rest for the
vector units), and the simulator's loop with the AFSMC.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numba
import numpy as np

import afsmc.adaptive_kernel as kernel
from afsmc.adaptive import AdaptiveFuzzySlidingMode, AFSMCParameters
from afsmc.adaptive_layout import AFSMC_LAYOUT
from afsmc.controller import KERNEL_SIGNATURE
from afsmc.fuzzy import memberships
from afsmc.hardware.actuator import IDEAL_ACTUATOR
from afsmc.hardware.friction import NO_FRICTION
from afsmc.hardware.sensor import IDEAL_SENSOR
from afsmc.lanes import lane_dot_rows, project_rows
from afsmc.lowlevel import function_addresses
from afsmc.plant import NOMINAL
from afsmc.plants.contract import DERIVATIVE_SIGNATURE
from afsmc.plants.pendulum import PAPER_PLANT
from afsmc.signals.disturbances import Disturbance
from afsmc.signals.reference import PAPER_REFERENCE
from study.sim.simulator import _reference_table, _rk4, compile_loop

__all__ = ["print_parts"]

_SAMPLES = 20_000


@numba.njit
def _memberships(xs: np.ndarray, p: np.ndarray, mu: np.ndarray, n_sets: int) -> float:
    acc = 0.0
    for k in range(xs.shape[0]):
        for i in range(4):
            acc += memberships(
                xs[k, i],
                p,
                kernel.HEADER + n_sets * i,
                p,
                kernel.HEADER + n_sets * (4 + i),
                n_sets,
                mu,
                n_sets * i,
            )
    return acc


@numba.njit
def _basis(xs: np.ndarray, p: np.ndarray, xi: np.ndarray, mu: np.ndarray, n_sets: int) -> float:
    n = n_sets**kernel.N_INPUTS
    acc = 0.0
    for k in range(xs.shape[0]):  # memberships, μ̄, ξ: basis_and_estimates without the sums
        for i in range(4):
            at = n_sets * i
            total = kernel._memberships(
                xs[k, i], p, kernel.HEADER + at, p, kernel.HEADER + 4 * n_sets + at, n_sets, mu, at
            )
            kernel._normalise(mu, at, n_sets, total)
        pairs = n_sets * n_sets
        first, second = mu[4 * n_sets : 4 * n_sets + pairs], mu[4 * n_sets + pairs :]
        kernel._outer(mu, 0, mu, n_sets, n_sets, first)
        kernel._outer(mu, 2 * n_sets, mu, 3 * n_sets, n_sets, second)
        kernel._outer(first, 0, second, 0, pairs, xi)
        acc += xi[k % n]
    return acc


@numba.njit
def _basis_and_estimates(
    xs: np.ndarray, p: np.ndarray, z: np.ndarray, xi: np.ndarray, mu: np.ndarray
) -> float:
    acc = 0.0
    for k in range(xs.shape[0]):
        acc += kernel.basis_and_estimates(xs[k], p, z, xi, mu)[0]
    return acc


@numba.njit
def _estimates(samples: int, z: np.ndarray, xi: np.ndarray, n: int) -> float:
    acc = 0.0
    for k in range(samples):
        z[2 + k % n] += 1e-300 * acc  # a dependency, so that the sums are not hoisted
        acc += lane_dot_rows(xi, z, 2, n, 6, n)[0]
    return acc


@numba.njit
def _updates(samples: int, z: np.ndarray, xi: np.ndarray, initial: np.ndarray, n: int) -> float:
    acc = 0.0
    rows = (initial[0], initial[1], initial[2], initial[3], initial[4], initial[5])
    for k in range(samples):
        step = 1e-9 * (1.0 + 1e-3 * (k % 7))
        steps = (step, -step, step, -step, step, -step)
        bounds = (16.0, 16.0, 1.9, 1.9, 1.9, 1.9)
        acc += project_rows(xi, z, 2, n, 6, steps, bounds, rows, 0, n)[0]
    return acc


@numba.njit
def _guard(samples: int, n: int) -> int:
    passed = 0
    for k in range(samples):
        passed += kernel._guard_passes_surely(
            1.0 + k * 1e-12, 0.1, 0.1, 1.0, 0.99, 1e-6, 1e-6, 1e-6, 1e-6, 1.9, 0.1, n
        )
    return passed


@numba.njit
def _kernel(step: Any, xs: np.ndarray, p: np.ndarray, z: np.ndarray, r: np.ndarray) -> float:
    u = np.zeros(2)
    diag = np.zeros(4)
    acc = 0.0
    for k in range(xs.shape[0]):
        step(k * 1e-3, 1e-3, xs[k], r, z, p, u, diag)
        acc += u[0]
    return acc


@numba.njit
def _plant(samples: int, plant: np.ndarray) -> float:
    x = np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    u = np.array([0.1, -0.1])
    d_p = np.zeros(8)
    for k in range(samples):
        _rk4(x, u, k * 1e-3, 1e-3, plant, 0, 0, d_p)
    return x[0]


def _per_sample(function: Callable[[], Any], repeats: int = 7) -> float:
    function()
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        function()
        best = min(best, time.process_time() - start)
    return best / _SAMPLES * 1e9


def print_parts() -> None:
    """Print the per-part breakdown of one AFSMC sample (ns per sample, ms per 20 s run)."""
    ctrl = AdaptiveFuzzySlidingMode()
    frozen = AdaptiveFuzzySlidingMode(AFSMCParameters(adaptation_scale=0.0))
    p, z0 = ctrl.parameters(), ctrl.initial_state(np.zeros(4))
    n, n_sets = ctrl.grid.n_rules, ctrl.grid.n_sets
    header = AFSMC_LAYOUT.unpack(p)  # the defaults: θ0, w0 row-constant (the kernel's path)
    xs = np.random.default_rng(1).normal(scale=0.1, size=(_SAMPLES, 4))
    xi, mu = ctrl.grid.basis(xs[0]), np.empty(4 * n_sets + 2 * n_sets**2)
    reference = PAPER_REFERENCE(0.0)
    none = Disturbance()
    loop_args = (
        NOMINAL.as_array(),
        0,
        np.array([0.2, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        np.array(PAPER_PLANT.lower),
        np.array(PAPER_PLANT.upper),
        np.array([0, 1], dtype=np.int64),  # the angles: the states with a finite bound
        np.array(PAPER_PLANT.track_states, dtype=np.int64),
        np.ones(8, dtype=np.int64),
        np.empty(0, dtype=np.int64),  # no noisy state
        none.code,
        none.as_array(),
        _reference_table(PAPER_REFERENCE.as_array(), 1e-3, _SAMPLES),
        1e-3,
        _SAMPLES,
        1,
        np.inf,
        np.zeros(8),
        0,
        np.inf,
        np.empty((0, 1, 6)),  # no disturbance table (a noise disturbance would have one)
        np.empty((0, 4)),  # no measurement noise table
        False,  # no joint friction
        NO_FRICTION.as_array(),
        False,  # the ideal sensor
        IDEAL_SENSOR.as_array(1e-3),
        np.array([0, 1], dtype=np.int64),  # the angles
        np.array([2, 3], dtype=np.int64),  # and their rates
        False,  # the ideal actuator
        IDEAL_ACTUATOR.as_array(),
    )
    rows = {
        "memberships (4 inputs, 4 × n_sets exp)": lambda: _memberships(xs, p, mu, n_sets),
        "+ μ̄ and ξ (normalised, outer products)": lambda: _basis(xs, p, xi, mu, n_sets),
        "f̂, Ĝ alone (6 lane sums over N)": lambda: _estimates(_SAMPLES, z0.copy(), xi, n),
        "ξ + f̂, Ĝ (basis_and_estimates)": lambda: _basis_and_estimates(xs, p, z0, xi, mu),
        "θ, w updates + drift norms (6 × N)": lambda: _updates(
            _SAMPLES, z0.copy(), xi, np.asarray(header["initial_row_values"]), n
        ),
        "Ĝ guard, shortcut test": lambda: _guard(_SAMPLES, n),
        "kernel, whole sample": lambda: _kernel(ctrl.kernel, xs, p, z0.copy(), reference),
        "kernel, adaptive laws off": lambda: _kernel(
            frozen.kernel, xs, frozen.parameters(), z0.copy(), reference
        ),
        "plant, one RK4 step": lambda: _plant(_SAMPLES, NOMINAL.as_array()),
        "simulator loop (_run) with the AFSMC": lambda: compile_loop()(
            function_addresses(ctrl.kernel, KERNEL_SIGNATURE),
            function_addresses(PAPER_PLANT.derivative, DERIVATIVE_SIGNATURE),
            p,
            z0.copy(),
            *loop_args,
        ),
    }
    print(f"(parts) one AFSMC sample, {n} rules, CPU time, best of 7 × {_SAMPLES:,} calls")
    for label, function in rows.items():
        ns = _per_sample(function)
        print(f"    {label:<40}{ns:>8.0f} ns/sample{ns * 20_000 / 1e6:>8.1f} ms per 20 s run")
