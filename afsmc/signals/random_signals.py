"""Counter-based random numbers: pure functions of (seed, index, channel).

A run's noise must be the same in every process and whatever the order of runs, so no
generator state is carried: each sample is a hash (SplitMix64) of its coordinates, turned into
a standard normal by Box–Muller.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["counter_normal", "counter_uniform"]

_MASK = np.uint64(0xFFFFFFFFFFFFFFFF)


@numba.njit(cache=True)
def _splitmix64(x: np.uint64) -> np.uint64:
    x = x + np.uint64(0x9E3779B97F4A7C15)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@numba.njit(cache=True)
def counter_uniform(seed: int, index: int, channel: int) -> float:
    """A uniform number in (0, 1) determined by (seed, index, channel) alone."""
    h = _splitmix64(np.uint64(seed))
    h = _splitmix64(h ^ np.uint64(index))
    h = _splitmix64(h ^ np.uint64(channel + 0x51ED))
    return ((h >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def counter_normal(seed: int, index: int, channel: int) -> float:
    """A standard normal number determined by (seed, index, channel) alone (Box–Muller)."""
    u1 = counter_uniform(seed, index, 2 * channel)
    u2 = counter_uniform(seed, index, 2 * channel + 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
