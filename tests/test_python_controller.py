"""Controllers in plain Python (afsmc.python_controller): the same loop, rows and metrics."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

from afsmc import registry
from afsmc.checks import check_controller
from afsmc.controller import N_DIAGNOSTICS, ControllerStep
from afsmc.python_controller import PythonController, python_kernel, running
from baselines.lqr import LinearQuadraticRegulator, LQRParameters
from study.config.study_config import parse_config
from study.run.runner import EXCEPTION_CAUSE, run_study
from study.sim.metrics import METRIC_COLUMNS
from study.sim.simulator import SimulationSettings, simulate

RTOL = 1e-12
"""Rows of the Python LQR and the kernel LQR agree to this relative tolerance (measured: bit
for bit, as both evaluate the same expression in the same order; the tolerance leaves room
for a BLAS that sums a 2×4 product in another order)."""


class PythonLQR(PythonController):
    """The "lqr" kernel's law, u = B_q⁻¹ (ÿ_d − A_q x_d) + K (x_d − x), in numpy."""

    def __init__(self, name: str = "lqr-python", **weights: Any) -> None:
        compiled = LinearQuadraticRegulator(LQRParameters(**weights))
        self.name = name
        self.K = np.ascontiguousarray(compiled.K)
        self.B_inv = np.ascontiguousarray(np.linalg.inv(compiled.B[2:4, :]))
        self.A_acc = np.ascontiguousarray(compiled.A[2:4, :])

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        x_d = r[0:4]
        u = self.B_inv @ (r[4:6] - self.A_acc @ x_d) + self.K @ (x_d - x[0:4])
        return ControllerStep(u=u, state=z.copy())


class Raising(PythonLQR):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        if t >= 0.1:
            raise RuntimeError(f"boom at t={t:.3f}")
        return super().step(t, dt, x, r, z)


class WrongShape(PythonLQR):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.zeros(3), state=z.copy())


class Integrating(PythonController):
    """A stateful law (PD plus integral), to check the state is carried from sample to sample."""

    name = "pid-python"

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        e = r[0:2] - x[0:2]
        z_next = z + dt * e
        u = -(60.0 * e + 10.0 * (r[2:4] - x[2:4]) + 5.0 * z_next)
        return ControllerStep(u=u, state=z_next, diagnostics=np.array([np.nan, np.nan, 0, 0]))


@pytest.fixture
def python_lqr() -> Iterator[None]:
    registry.register_controller("lqr-python", PythonLQR)
    registry.register_controller("raising-python", lambda **kw: Raising("raising-python", **kw))
    yield
    registry.unregister_controller("lqr-python")
    registry.unregister_controller("raising-python")


STUDY = """
[study]
name = "python"
seed = 4
[[controllers]]
name = "lqr"
[[controllers]]
name = "lqr-python"
[[controllers]]
name = "lqr"
label = "lqr-heavy"
params = { R = [0.1, 0.1] }
[[controllers]]
name = "lqr-python"
label = "lqr-python-heavy"
params = { R = [0.1, 0.1] }
[simulation]
T = 2.0
[axes]
disturbance = [
    { label = "none" },
    { label = "hum", kind = "noise", amplitude = 0.05, cutoff = 10.0 },
]
mass = { m1 = [1.0, 1.5] }
[output]
store_every = 10
"""


@pytest.mark.usefixtures("python_lqr")
def test_a_python_controller_gives_the_rows_of_the_same_law_as_a_kernel(tmp_path: Path) -> None:
    summary = run_study(parse_config(STUDY, file="python.toml"), tmp_path, jobs=1, progress=False)
    table = summary.table.set_index(["disturbance", "m1_factor"])
    numeric = [
        c for c in METRIC_COLUMNS if c != "wall_time" and pd.api.types.is_float_dtype(table[c])
    ]
    for kernel_label, python_label in (("lqr", "lqr-python"), ("lqr-heavy", "lqr-python-heavy")):
        kernel = table[table["controller"] == kernel_label]
        python = table[table["controller"] == python_label]
        assert len(kernel) == len(python) == 4
        assert kernel["success"].all()
        assert python["success"].tolist() == kernel["success"].tolist()
        np.testing.assert_allclose(
            python[numeric].to_numpy(),
            kernel[numeric].to_numpy(),
            rtol=RTOL,
            atol=0.0,
            equal_nan=True,
        )
    heavy = table[table["controller"] == "lqr-python-heavy"]["u_peak"]
    light = table[table["controller"] == "lqr-python"]["u_peak"]
    assert (heavy < light).all()  # the parameters reached the Python law


def test_the_python_lqr_passes_the_contract_checks() -> None:
    results = check_controller(PythonLQR(), on_fail=None)
    assert [r.status for r in results] == ["passed"] * len(results)


def test_state_is_carried_between_samples() -> None:
    result = simulate(Integrating(), settings=SimulationSettings(T=1.0))
    assert result.success, result.message
    # reproduce the first samples by hand from the recorded states
    z = np.zeros(2)
    for k in range(3):
        x, r = result.states[k], result.reference[k]
        e = r[0:2] - x[0:2]
        z = z + 1e-3 * e
        expected = -(60.0 * e + 10.0 * (r[2:4] - x[2:4]) + 5.0 * z)
        np.testing.assert_array_equal(result.inputs[k], expected)


@pytest.mark.usefixtures("python_lqr")
def test_a_step_that_raises_is_a_failed_row(tmp_path: Path) -> None:
    text = (
        '[[controllers]]\nname = "raising-python"\n[simulation]\nT = 0.5\n'
        "[axes]\ninitial_angles = [[0.2, 0.2]]\n"
    )
    table = run_study(parse_config(text, file="r.toml"), tmp_path, jobs=1, progress=False).table
    assert table["cause"].tolist() == [EXCEPTION_CAUSE]
    assert table["message"].str.contains("RuntimeError: boom at t=0.100").all()


def test_a_wrong_shape_names_the_controller_and_the_output() -> None:
    with pytest.raises(ValueError, match=r"lqr-python\.step: u has shape \(3,\), expected \(2,\)"):
        simulate(WrongShape(), settings=SimulationSettings(T=0.01))


def test_the_generic_kernel_needs_an_active_controller() -> None:
    args = [np.zeros(n) for n in (4, 6, 0, 0, 2, N_DIAGNOSTICS)]
    with pytest.raises(RuntimeError, match="no Python controller is active"):
        python_kernel(0.0, 1e-3, *args)
    controller = PythonLQR()
    with running(controller):
        assert python_kernel(0.0, 1e-3, *args) == 0


def test_threads_each_run_their_own_controller() -> None:
    settings = SimulationSettings(T=0.5)
    controllers = [PythonLQR(), Integrating()] * 2
    serial = [simulate(c, settings=settings).inputs for c in controllers]
    barrier = threading.Barrier(len(controllers))

    def run(c: PythonController) -> np.ndarray:
        barrier.wait()
        return simulate(c, settings=settings).inputs

    with ThreadPoolExecutor(len(controllers)) as pool:
        threaded = list(pool.map(run, controllers))
    for a, b in zip(serial, threaded, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_python_controller_in_the_python_control_adapter() -> None:
    from afsmc.registry import make_controller
    from study.sim.interop import closed_loop_response

    python = closed_loop_response(PythonLQR(), T=0.5)
    compiled = closed_loop_response(make_controller("lqr"), T=0.5)
    np.testing.assert_allclose(python.states, compiled.states, rtol=0, atol=1e-9)


class Keeping(PythonLQR):
    """Keeps every x, r and z it is handed (a log a user might write)."""

    def __init__(self) -> None:
        super().__init__(name="lqr-keeping")
        self.kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        self.kept.append((x, r, z))
        return super().step(t, dt, x, r, z)


def test_arrays_a_python_step_keeps_stay_what_it_was_given():
    """The loop's vectors live on its stack and change every sample: ``step`` gets copies, so
    what it keeps still holds that sample's values after the run (not the last sample's, nor
    freed memory)."""
    controller = Keeping()
    result = simulate(controller, settings=SimulationSettings(T=0.05))
    assert len(controller.kept) == result.states.shape[0]
    for k, (x, r, z) in enumerate(controller.kept):
        np.testing.assert_array_equal(x[0:4], result.states[k])
        np.testing.assert_array_equal(r, result.reference[k])
        assert z.shape == (0,)
        assert not x.flags.writeable
