"""afsmc.checks: every check passes on a good controller and fails on the fault it names."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
import pytest

from afsmc import checks
from afsmc.controller import STATUS_OK, Controller, ControllerStep
from afsmc.python_controller import PythonController
from afsmc.signals.reference import PAPER_REFERENCE


class PD(PythonController):
    """A PD law with a sign that holds the pendulum up (G(0) = −4/3 I)."""

    name = "pd"

    def __init__(self, gain: float = 1.0) -> None:
        self.gain = gain

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        u = -self.gain * (60.0 * (r[0:2] - x[0:2]) + 10.0 * (r[2:4] - x[2:4]))
        return ControllerStep(u=u, state=z.copy())


class WrongSign(PD):
    def __init__(self) -> None:
        super().__init__(gain=-20.0)  # pushes the pendulum over within 0.2 s


class WrongShape(PD):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.zeros(2), state=np.zeros(3))


class BadStatus(PD):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.zeros(2), state=z.copy(), status=7)


class NotFinite(PD):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.array([np.nan, 0.0]), state=z.copy())


_calls = itertools.count()


class NonDeterministic(PD):
    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        out = super().step(t, dt, x, r, z)
        return ControllerStep(u=out.u + next(_calls), state=out.state)


class BadDescribe(PD):
    def describe(self) -> dict[str, Any]:
        return {"name": "someone else"}


@numba.njit(cache=True)
def _mutating_kernel(
    t: float,
    dt: float,
    x: np.ndarray,
    r: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    u: np.ndarray,
    diag: np.ndarray,
) -> int:
    x[0] += 1.0  # the fault under test: the kernel writes into the measured state
    u[0] = 0.0
    u[1] = 0.0
    return STATUS_OK


class Mutating(Controller):
    name = "mutating"
    kernel = staticmethod(_mutating_kernel)
    _packed = np.zeros(1)

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(0)


class StepDisagrees(Mutating):
    """A kernel controller whose hand-written step does not match its kernel."""

    name = "step-disagrees"

    def step(
        self, t: float, dt: float, x: np.ndarray, r: np.ndarray, z: np.ndarray
    ) -> ControllerStep:
        return ControllerStep(u=np.ones(2), state=np.array(z, copy=True))


class BadInitialState(PD):
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(2, dtype=np.float32)


class BadInformation(PD):
    def information(self) -> Any:
        return {"drift": "a dict, not a declaration"}


class BadParameters(PD):
    def parameters(self) -> np.ndarray:
        return np.array([np.inf])


FAULTS: list[tuple[Callable[[Controller], None], Controller]] = [
    (checks.check_initial_state, BadInitialState()),
    (checks.check_parameters, BadParameters()),
    (checks.check_describe, BadDescribe()),
    (checks.check_information, BadInformation()),
    (checks.check_step_shapes, WrongShape()),
    (checks.check_no_input_mutation, Mutating()),
    (checks.check_status_codes, BadStatus()),
    (checks.check_determinism, NonDeterministic()),
    (checks.check_kernel_matches_step, StepDisagrees()),
    (checks.check_finite_outputs, NotFinite()),
    (checks.check_closed_loop_stays_upright, WrongSign()),
]


def test_every_check_has_a_fault_that_fails_it() -> None:
    assert [check for check, _ in FAULTS] == list(checks.yield_checks(PD()))


@pytest.mark.parametrize(("check", "faulty"), FAULTS, ids=[c.__name__ for c, _ in FAULTS])
def test_each_check_passes_a_good_controller_and_fails_its_fault(
    check: Callable[[Controller], None], faulty: Controller
) -> None:
    check(PD())
    with pytest.raises(Exception):  # noqa: B017, PT011  (an AssertionError or the law's own)
        check(faulty)


def test_check_controller_reports_without_pytest() -> None:
    results = checks.check_controller(WrongSign(), on_fail=None)
    by_name = {r.check_name: r.status for r in results}
    assert by_name.pop("check_closed_loop_stays_upright") == "failed"
    assert set(by_name.values()) == {"passed"}


def test_check_controller_raises_naming_the_check() -> None:
    with pytest.raises(AssertionError, match="pd: check_closed_loop_stays_upright failed"):
        checks.check_controller(WrongSign())


def test_expected_failures_are_xfail() -> None:
    results = checks.check_controller(
        WrongSign(), expected_failed_checks={"check_closed_loop_stays_upright": "wrong sign"}
    )
    assert {r.status for r in results} == {"passed", "xfail"}
    with pytest.raises(ValueError, match="on_fail"):
        checks.check_controller(PD(), on_fail="warn")


def test_checks_leave_the_controller_alone() -> None:
    controller = PD(gain=2.0)
    checks.check_controller(controller)
    assert controller.gain == 2.0


def test_nominal_reference_is_the_papers() -> None:
    np.testing.assert_allclose(
        checks.nominal_inputs(0.37)[1], PAPER_REFERENCE(0.37), rtol=0, atol=1e-15
    )


def test_parametrize_with_checks_marks_expected_failures() -> None:
    mark = checks.parametrize_with_checks(
        [PD(), WrongSign()],
        expected_failed_checks=lambda c: (
            {"check_closed_loop_stays_upright": "sign"} if isinstance(c, WrongSign) else {}
        ),
    )
    params = mark.args[1]
    assert mark.args[0] == ("controller", "check")
    assert len(params) == 2 * len(list(checks.yield_checks(PD())))
    xfails = [p.id for p in params if p.marks]
    assert xfails == ["pd-check_closed_loop_stays_upright"]


@checks.parametrize_with_checks([PD()])
def test_a_plugin_authors_three_lines(
    controller: Controller, check: Callable[[Controller], None]
) -> None:
    check(controller)
