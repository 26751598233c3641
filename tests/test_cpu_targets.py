"""The same run, bit for bit, whatever vector instructions the CPU has.

The kernels fix their order of operations (explicit 8-lane sums, no fast-math), so the code
numba compiles for an AVX-512 machine, an AVX2 one or a plain x86-64 one computes the same
numbers. This compiles everything again for the generic x86-64 target (``NUMBA_CPU_NAME``,
with its own cache folder) in a subprocess and compares runs of every kind of kernel.
"""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

_RUNS = """
import hashlib, numpy as np
from afsmc.registry import make_controller
from study.sim.simulator import SimulationSettings, simulate
settings = SimulationSettings(T=1.0, noise_q=1e-4, noise_qdot=1e-3, noise_seed=5)
for name in ("afsmc", "afsmc-cl", "fsmc", "lqr", "lqr-carriage", "smc", "sta-smc"):
    run = simulate(make_controller(name), settings=settings)
    data = np.concatenate([run.states, run.inputs, run.sliding, run.adaptation], axis=1)
    print(name, hashlib.sha256(np.ascontiguousarray(data).tobytes()).hexdigest())
"""


def _digests(env: dict[str, str]) -> dict[str, str]:
    out = subprocess.run(
        [sys.executable, "-c", _RUNS], env=env, capture_output=True, text=True, check=True
    ).stdout
    return dict(line.split() for line in out.splitlines())


@pytest.mark.slow
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86-64 targets")
def test_runs_are_bit_identical_when_compiled_for_a_generic_x86_64(tmp_path: Path) -> None:
    here = _digests(dict(os.environ))
    generic = _digests(
        {**os.environ, "NUMBA_CPU_NAME": "generic", "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    )
    assert len(here) == 7
    assert generic == here
    assert len(set(here.values())) == 7  # seven different runs, not one compared seven times
    assert hashlib.sha256(b"").hexdigest() not in here.values()
