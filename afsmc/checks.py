"""Contract checks for any controller, in the spirit of scikit-learn's ``check_estimator``.

Each rule is a public ``check_<property>(controller)`` that works on a fresh copy of the
controller and asserts one fact of the contract of :mod:`afsmc.controller`. One generator,
:func:`yield_checks`, lists them; two front doors run them:

* :func:`check_controller` needs no pytest and returns one :class:`CheckResult` per check;
* :func:`parametrize_with_checks` makes a ``pytest.mark.parametrize`` over controllers and
  checks, for a plugin's test suite::

      @parametrize_with_checks([make_pd()])
      def test_contract(controller, check):
          check(controller)

The nominal inputs are a state off the paper's reference (so every term of a law is
exercised): x = (0.12, −0.05, 0.3, −0.2) at t = 0.37 s, Ts = 1 ms.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from afsmc.controller import N_DIAGNOSTICS, STATUS_CODES, STATUS_OK, Controller
from afsmc.information import ControllerInformation
from afsmc.plant import NOMINAL, acceleration
from afsmc.python_controller import running
from afsmc.signals.reference import PAPER_REFERENCE, SinusoidalReference

__all__ = [
    "CheckResult",
    "check_closed_loop_holds_on_its_plant",
    "check_closed_loop_stays_upright",
    "check_controller",
    "check_describe",
    "check_determinism",
    "check_finite_outputs",
    "check_information",
    "check_initial_state",
    "check_kernel_matches_step",
    "check_no_input_mutation",
    "check_parameters",
    "check_rebuilds_from_its_description",
    "check_status_codes",
    "check_step_shapes",
    "nominal_inputs",
    "parametrize_with_checks",
    "run_checks",
    "yield_checks",
]

T0, TS = 0.37, 1e-3
X0 = np.array([0.2, 0.2, 0.0, 0.0])
Check = Callable[[Controller], None]


def nominal_inputs(t: float = T0) -> tuple[np.ndarray, np.ndarray]:
    """A state off the reference and the paper's printed reference r(t) = (y_d, ẏ_d, ÿ_d).

    The reference is :data:`afsmc.signals.reference.PAPER_REFERENCE`, the simulator's own.

    Parameters
    ----------
    t : float, optional
        Time of the reference, s (default 0.37 s, the checks' nominal time).

    Returns
    -------
    x : ndarray, shape (8,)
        The measured state (q1, q2, q̇1, q̇2, xc, yc, ẋc, ẏc): (0.12, −0.05, 0.3, −0.2) rad and
        rad/s, then the carriage (0.4, −0.3) m and (0.2, 0.1) m/s; a new array on each call.
    r : ndarray, shape (6,)
        The paper's reference at ``t``: (y_d1, y_d2, ẏ_d1, ẏ_d2, ÿ_d1, ÿ_d2), rad, rad/s, rad/s².
    """
    x = np.array([0.12, -0.05, 0.3, -0.2, 0.4, -0.3, 0.2, 0.1])  # angles, rates, carriage
    return x, PAPER_REFERENCE(t)


def _kernel_call(
    controller: Controller, x: np.ndarray, r: np.ndarray, z: np.ndarray, p: np.ndarray
) -> tuple[int, np.ndarray, np.ndarray]:
    u, diag = np.zeros(2), np.zeros(N_DIAGNOSTICS)
    with running(controller):
        status = int(controller.kernel(T0, TS, x, r, z, p, u, diag))
    return status, u, diag


def _vector_ok(name: str, array: Any) -> None:
    assert isinstance(array, np.ndarray), f"{name} is a {type(array).__name__}, not an ndarray"
    assert array.dtype == np.float64, f"{name} has dtype {array.dtype}, expected float64"
    assert array.ndim == 1, f"{name} has shape {array.shape}, expected a vector"
    assert array.flags.c_contiguous, f"{name} is not C-contiguous"
    assert np.all(np.isfinite(array)), f"{name} is not finite: {array}"


def check_initial_state(controller: Controller) -> None:
    """``initial_state(x0)`` is a finite, contiguous float64 vector.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    _vector_ok("initial_state(x0)", copy.deepcopy(controller).initial_state(X0.copy()))


def check_parameters(controller: Controller) -> None:
    """``parameters()`` is a finite, contiguous float64 vector.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    _vector_ok("parameters()", copy.deepcopy(controller).parameters())


def check_describe(controller: Controller) -> None:
    """``describe()`` is a dict whose ``name`` is the controller's name.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    info = copy.deepcopy(controller).describe()
    assert isinstance(info, dict), f"describe() returned a {type(info).__name__}, not a dict"
    assert info.get("name") == controller.name, f"describe()['name'] = {info.get('name')!r}"


def _plain(value: Any) -> Any:
    """A value as a manifest's JSON holds it: arrays and numpy scalars as lists and numbers."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def check_rebuilds_from_its_description(controller: Controller) -> None:
    """Rebuilt by its registry name from ``describe()`` as a manifest records it (through
    JSON), less the keys its tags declare derived, it packs the same parameter vector, bit for
    bit: a results folder's recorded parameters say exactly what ran.

    Parameters
    ----------
    controller : Controller
        The controller under test: registered under its ``name``, it is rebuilt by
        :func:`afsmc.registry.make_controller` from a deep copy's ``describe()``.
    """
    from afsmc.registry import make_controller  # the registry imports every controller module

    derived = set(controller.tags().derived)
    described = copy.deepcopy(controller).describe()
    params = {k: v for k, v in described.items() if k != "name" and k not in derived}
    recorded = json.loads(json.dumps(params, default=_plain))
    try:
        rebuilt = make_controller(controller.name, **recorded)
    except (TypeError, ValueError) as exc:
        raise AssertionError(
            f"make_controller({controller.name!r}, **describe()) failed ({exc}); a derived "
            "describe() key belongs in the class's derived_parameters"
        ) from None
    same = np.array_equal(rebuilt.parameters(), controller.parameters())
    assert same, (
        f"rebuilt from describe() {recorded}, {controller.name!r} packs other parameters: "
        "describe() does not say what the controller runs"
    )


def check_information(controller: Controller) -> None:
    """``information()`` is None (nothing declared) or a :class:`ControllerInformation`.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    info = copy.deepcopy(controller).information()
    assert info is None or isinstance(info, ControllerInformation), (
        f"information() returned a {type(info).__name__}, expected None or "
        "afsmc.information.ControllerInformation"
    )


def check_step_shapes(controller: Controller) -> None:
    """``step`` returns u of shape (2,), a state of z's shape and 4 diagnostics.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x, r = nominal_inputs()
    z = c.initial_state(X0.copy())
    out = c.step(T0, TS, x, r, z)
    assert np.shape(out.u) == (2,), f"u has shape {np.shape(out.u)}, expected (2,)"
    assert np.shape(out.state) == z.shape, (
        f"state has shape {np.shape(out.state)}, expected {z.shape}"
    )
    assert np.shape(out.diagnostics) == (N_DIAGNOSTICS,), (
        f"diagnostics have shape {np.shape(out.diagnostics)}, expected ({N_DIAGNOSTICS},)"
    )


def check_no_input_mutation(controller: Controller) -> None:
    """The kernel leaves x, r and p alone (z is its to advance); ``step`` leaves z alone too.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x, r = nominal_inputs()
    p = c.parameters()
    before = {"x": x.copy(), "r": r.copy(), "p": p.copy()}
    _kernel_call(c, x, r, c.initial_state(X0.copy()).copy(), p)
    for name, value in (("x", x), ("r", r), ("p", p)):
        assert value.tobytes() == before[name].tobytes(), f"the kernel modified {name}"
    z = c.initial_state(X0.copy())
    z_before = z.copy()
    c.step(T0, TS, x, r, z)
    assert z.tobytes() == z_before.tobytes(), "step modified the caller's state z"
    assert x.tobytes() == before["x"].tobytes(), "step modified x"
    assert r.tobytes() == before["r"].tobytes(), "step modified r"


def check_status_codes(controller: Controller) -> None:
    """The status is one of the contract's codes, and OK on the nominal state.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x, r = nominal_inputs()
    status, _, _ = _kernel_call(c, x, r, c.initial_state(X0.copy()).copy(), c.parameters())
    assert status in STATUS_CODES, f"status {status} is not one of {STATUS_CODES}"
    assert status == STATUS_OK, f"status {status} on the nominal state, expected {STATUS_OK}"


def check_determinism(controller: Controller) -> None:
    """Two fresh copies given the same inputs give the same outputs, bit for bit.

    Parameters
    ----------
    controller : Controller
        The controller under test (two deep copies of it are stepped).
    """
    x, r = nominal_inputs()
    outs = []
    for _ in range(2):
        c = copy.deepcopy(controller)
        outs.append(c.step(T0, TS, x, r, c.initial_state(X0.copy())))
    first, second = outs
    for name in ("u", "state"):
        a, b = (np.asarray(getattr(o, name), dtype=np.float64) for o in (first, second))
        assert a.tobytes() == b.tobytes(), f"{name} differs between two identical calls"
    assert np.array_equal(first.diagnostics, second.diagnostics, equal_nan=True), (
        "diagnostics differ between two identical calls"
    )


def check_kernel_matches_step(controller: Controller) -> None:
    """The kernel the simulator calls and ``step`` agree, bit for bit.

    Parameters
    ----------
    controller : Controller
        The controller under test (the kernel and ``step`` each run on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x, r = nominal_inputs()
    z = c.initial_state(X0.copy()).copy()
    status, u, diag = _kernel_call(c, x, r, z, c.parameters())
    out = copy.deepcopy(controller).step(T0, TS, x, r, c.initial_state(X0.copy()))
    assert status == out.status, f"kernel status {status}, step status {out.status}"
    assert u.tobytes() == np.asarray(out.u, dtype=np.float64).tobytes(), (
        f"kernel u {u}, step u {out.u}"
    )
    assert z.tobytes() == np.asarray(out.state, dtype=np.float64).tobytes(), (
        "kernel and step advance the state differently"
    )
    assert np.array_equal(diag, np.asarray(out.diagnostics, dtype=np.float64), equal_nan=True)


def check_finite_outputs(controller: Controller) -> None:
    """On the nominal state, u, the next state and the adaptation diagnostics are finite.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x, r = nominal_inputs()
    out = c.step(T0, TS, x, r, c.initial_state(X0.copy()))
    assert np.all(np.isfinite(out.u)), f"u is not finite: {out.u}"
    assert np.all(np.isfinite(out.state)), "the next state is not finite"
    assert np.all(np.isfinite(np.asarray(out.diagnostics)[2:])), "‖θ−θ0‖, ‖w−w0‖ not finite"


def check_closed_loop_stays_upright(controller: Controller) -> None:
    """0.2 s of closed loop from q(0) = (0.2, 0.2) on the nominal plant: finite, |q| < π/2.

    Parameters
    ----------
    controller : Controller
        The controller under test (the check works on a deep copy of it).
    """
    c = copy.deepcopy(controller)
    x = X0.copy()
    z = c.initial_state(X0.copy())
    p, d = NOMINAL.as_array(), np.zeros(2)
    for k in range(200):
        _, r = nominal_inputs(k * TS)
        out = c.step(k * TS, TS, x.copy(), r, z)
        assert out.status == STATUS_OK, f"status {out.status} at t = {k * TS:.3f} s"
        u = np.asarray(out.u, dtype=np.float64)
        z = np.asarray(out.state, dtype=np.float64)
        x[2:] += TS * acceleration(x, u, d, p)  # semi-implicit Euler: enough for 0.2 s
        x[:2] += TS * x[2:]
        upright = bool(np.all(np.isfinite(x)) and np.all(np.abs(x[:2]) < math.pi / 2))
        assert upright, f"the pendulum fell or diverged at t = {k * TS:.3f} s: x = {x}"


def check_closed_loop_holds_on_its_plant(controller: Controller) -> None:
    """0.2 s of closed loop on the plant of the controller's family, from its x0 on its own
    reference: finite and inside the plant's bounds (for a controller of another family than
    the pendulum; :attr:`~afsmc.controller.Controller.plant_family`).

    Parameters
    ----------
    controller : Controller
        The controller under test, whose
        :attr:`~afsmc.controller.Controller.plant_family` chooses the plant (the check works
        on a deep copy of it).
    """
    from afsmc.plants.registry import available_plants, get_plant

    family = [
        get_plant(n) for n in available_plants() if get_plant(n).family == controller.plant_family
    ]
    assert family, f"no registered plant of the family {controller.plant_family!r}"
    plant = next((p for p in family if p.nominal_model == p.name), family[0])
    c = copy.deepcopy(controller)
    x = plant.initial_state(plant.x0)
    xm = np.zeros(8)
    z = c.initial_state(np.concatenate([x, np.zeros(8 - len(x))]))
    p, d, dx = plant.packed(), np.zeros(2), np.empty(len(x))
    reference = SinusoidalReference(**{k: (v[0], v[1]) for k, v in plant.reference.items()})
    for k in range(200):
        t = k * TS
        r = reference(t)
        xm[: len(x)] = x
        out = c.step(t, TS, xm.copy(), r, z)
        assert out.status == STATUS_OK, f"status {out.status} at t = {t:.3f} s"
        z = np.asarray(out.state, dtype=np.float64)
        plant.derivative(x, np.asarray(out.u, dtype=np.float64), d, p, dx)
        x[2:4] += TS * dx[2:4]  # semi-implicit Euler: enough for 0.2 s
        x[0:2] += TS * x[2:4]
        x[4:] += TS * dx[4:]
        inside = all(lo <= v <= hi for v, lo, hi in zip(x, plant.lower, plant.upper, strict=True))
        assert np.all(np.isfinite(x)), f"plant {plant.name!r} diverged at t = {t:.3f} s"
        assert inside, f"plant {plant.name!r} left its bounds at t = {t:.3f} s: x = {x}"


def _registered(name: str) -> bool:
    from afsmc.registry import available_controllers

    return name in available_controllers()


def yield_checks(controller: Controller) -> Iterator[Check]:
    """Every check that applies to ``controller``, in a fixed order, chosen by its tags.

    A registered controller must rebuild from its description (a controller built outside the
    registry has no name to be rebuilt by). The closed-loop check runs on the pendulum for a
    controller of the pendulum's family (or of none declared), else on a plant of its own
    family (:class:`~afsmc.controller.ControllerTags`).

    Parameters
    ----------
    controller : Controller
        The controller whose tags and registry name choose the checks.

    Yields
    ------
    callable
        A check: called with a controller, it returns None or raises :class:`AssertionError`.
    """
    yield check_initial_state
    yield check_parameters
    yield check_describe
    yield check_information
    yield check_step_shapes
    yield check_no_input_mutation
    yield check_status_codes
    yield check_determinism
    yield check_kernel_matches_step
    yield check_finite_outputs
    tags = controller.tags()
    if _registered(controller.name):
        yield check_rebuilds_from_its_description
    if tags.plant_family in (None, "pendulum"):
        yield check_closed_loop_stays_upright
    else:
        yield check_closed_loop_holds_on_its_plant


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check on one controller.

    Attributes
    ----------
    controller : str
        The controller's name.
    check_name : str
        The check's function name.
    status : str
        ``"passed"``, ``"failed"`` or ``"xfail"`` (failed, and listed as expected).
    exception : BaseException or None
        What the check raised.
    """

    controller: str
    check_name: str
    status: str
    exception: BaseException | None = None


def check_controller(
    controller: Controller,
    *,
    expected_failed_checks: Mapping[str, str] | None = None,
    on_fail: str | None = "raise",
) -> list[CheckResult]:
    """Run every contract check on ``controller``.

    Parameters
    ----------
    controller : Controller
        A kernel controller or a :class:`~afsmc.python_controller.PythonController`.
    expected_failed_checks : mapping, optional
        ``{check_name: reason}`` of checks expected to fail (reported as ``"xfail"``).
    on_fail : {"raise", None}
        ``"raise"`` (default): raise the first unexpected failure; None: only report it.

    Returns
    -------
    list of CheckResult

    Raises
    ------
    AssertionError
        With ``on_fail="raise"``, naming the controller and the failed check.
    ValueError
        If ``on_fail`` is neither ``"raise"`` nor None.
    """
    return run_checks(
        "check_controller",
        controller.name,
        controller.name,
        controller,
        list(yield_checks(controller)),
        expected_failed_checks,
        on_fail,
    )


def run_checks(
    owner: str,
    name: str,
    label: str,
    subject: Any,
    checks: Iterable[Callable[[Any], None]],
    expected_failed_checks: Mapping[str, str] | None,
    on_fail: str | None,
) -> list[CheckResult]:
    """Run ``checks`` on ``subject`` (a controller or a plant): one :class:`CheckResult` each.

    Parameters
    ----------
    owner : str
        The calling function, named in the error for a bad ``on_fail``.
    name : str
        The subject's name in the results.
    label : str
        How a failure names the subject (``"smc"``, ``"plant 'arm'"``).
    subject : object
        What every check is given.
    checks : iterable of callable
        The checks, in order.
    expected_failed_checks : mapping or None
        ``{check_name: reason}`` of checks expected to fail (reported as ``"xfail"``).
    on_fail : {"raise", None}
        ``"raise"``: raise the first unexpected failure; None: only report it.

    Returns
    -------
    list of CheckResult

    Raises
    ------
    AssertionError
        With ``on_fail="raise"``, naming the subject and the failed check.
    ValueError
        If ``on_fail`` is neither ``"raise"`` nor None.
    """
    if on_fail not in ("raise", None):
        raise ValueError(f"{owner}: on_fail={on_fail!r}, expected 'raise' or None")
    expected = dict(expected_failed_checks or {})
    results = []
    for check in checks:
        check_name = check.__name__
        try:
            check(subject)
        except Exception as exc:
            if check_name in expected:
                results.append(CheckResult(name, check_name, "xfail", exc))
                continue
            if on_fail == "raise":
                raise AssertionError(f"{label}: {check_name} failed: {exc}") from exc
            results.append(CheckResult(name, check_name, "failed", exc))
        else:
            results.append(CheckResult(name, check_name, "passed"))
    return results


def parametrize_with_checks(
    controllers: Iterable[Controller],
    *,
    expected_failed_checks: Callable[[Controller], Mapping[str, str]] | None = None,
) -> Any:
    """A ``pytest.mark.parametrize("controller, check", ...)`` over controllers and checks.

    Parameters
    ----------
    controllers : iterable of Controller
        The controllers to check.
    expected_failed_checks : callable, optional
        ``controller -> {check_name: reason}``; those checks are marked ``xfail(strict=True)``.

    Returns
    -------
    pytest.MarkDecorator
        Ids are ``<controller name>-<check name>``.
    """
    import pytest

    params = []
    for controller in controllers:
        expected = dict(expected_failed_checks(controller)) if expected_failed_checks else {}
        for check in yield_checks(controller):
            marks = (
                [pytest.mark.xfail(reason=expected[check.__name__], strict=True)]
                if check.__name__ in expected
                else []
            )
            params.append(
                pytest.param(
                    controller, check, marks=marks, id=f"{controller.name}-{check.__name__}"
                )
            )
    return pytest.mark.parametrize(("controller", "check"), params)
