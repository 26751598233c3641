"""Contract checks for any plant, as :mod:`afsmc.checks` has for controllers.

Each rule is a public ``check_plant_<property>(plant)`` that asserts one fact of the contract of
:mod:`afsmc.plants.contract`; :func:`yield_plant_checks` lists them and :func:`check_plant` runs
them (no pytest needed) and returns one :class:`~afsmc.checks.CheckResult` per check. The
states, torques and inputs are drawn from a seeded generator inside the plant's
:attr:`~afsmc.plants.contract.Plant.fuzzy_ranges`, so every check is reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping

import numpy as np

from afsmc.checks import CheckResult, run_checks
from afsmc.plants.contract import Plant

__all__ = [
    "check_plant",
    "check_plant_derivative_is_deterministic",
    "check_plant_disturbance_enters_linearly",
    "check_plant_drift_and_gain",
    "check_plant_gain_by_finite_differences",
    "check_plant_kinematics",
    "check_plant_leaves_inputs_alone",
    "check_plant_linearises",
    "check_plant_mismatch_changes_parameters",
    "check_plant_packs",
    "check_plant_reference_within_bounds",
    "yield_plant_checks",
]

N_STATES = 50
"""Random states each numerical check uses."""
RTOL = 1e-6
"""Relative tolerance of f + G u against the derivative (and of finite differences)."""
PlantCheck = Callable[[Plant], None]


def _states(plant: Plant, n: int = N_STATES, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.zeros((n, plant.n_states))
    for i, (low, high) in enumerate(plant.fuzzy_ranges):
        x[:, i] = rng.uniform(low, high, n)
    if plant.n_states > 4:
        x[:, 4:] = rng.normal(scale=0.1, size=(n, plant.n_states - 4))
    return x


def _derivative(
    plant: Plant, x: np.ndarray, u: np.ndarray, d: np.ndarray, p: np.ndarray
) -> np.ndarray:
    dx = np.full(plant.n_states, np.nan)
    plant.derivative(
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(u, dtype=np.float64),
        np.ascontiguousarray(d, dtype=np.float64),
        p,
        dx,
    )
    return dx


def check_plant_packs(plant: Plant) -> None:
    """``packed()`` is a finite float64 vector, the same on every call.

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    assert isinstance(p, np.ndarray), f"packed() gave a {type(p).__name__}, not an ndarray"
    assert p.dtype == np.float64, f"packed() has dtype {p.dtype}, expected float64"
    assert p.ndim == 1, f"packed() has shape {p.shape}, expected a vector"
    assert np.all(np.isfinite(p)), f"packed() is not finite: {p}"
    assert p.tobytes() == plant.packed().tobytes(), "packed() differs between two calls"


def check_plant_mismatch_changes_parameters(plant: Plant) -> None:
    """Each parameter a study may scale changes the packed vector when scaled by 1.5.

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    base = plant.packed()
    for name in plant.mismatch:
        changed = plant.packed({name: 1.5})
        assert changed.shape == base.shape, f"scaling {name} changed the packed length"
        assert not np.array_equal(changed, base), f"scaling {name} by 1.5 changes nothing"


def check_plant_kinematics(plant: Plant) -> None:
    """The derivative is finite and its first two entries are the rates (q̇ = dq/dt).

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    for x in _states(plant, 10):
        dx = _derivative(plant, x, np.array([0.3, -0.2]), np.array([0.1, 0.05]), p)
        assert np.all(np.isfinite(dx)), f"ẋ is not finite at x = {x}: {dx}"
        assert dx[0] == x[2], f"ẋ[0] = {dx[0]} is not q̇1 = {x[2]}"
        assert dx[1] == x[3], f"ẋ[1] = {dx[1]} is not q̇2 = {x[3]}"


def check_plant_leaves_inputs_alone(plant: Plant) -> None:
    """The derivative writes only dx: x, u, d and p are left as they were.

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    x, u, d = _states(plant, 1)[0], np.array([0.3, -0.2]), np.array([0.1, 0.05])
    before = [a.copy() for a in (x, u, d, p)]
    _derivative(plant, x, u, d, p)
    for name, now, then in zip(("x", "u", "d", "p"), (x, u, d, p), before, strict=True):
        assert now.tobytes() == then.tobytes(), f"the derivative modified {name}"


def check_plant_derivative_is_deterministic(plant: Plant) -> None:
    """Two calls with the same arguments give the same ẋ, bit for bit.

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    x, u, d = _states(plant, 1, seed=3)[0], np.array([0.7, 0.1]), np.zeros(2)
    assert _derivative(plant, x, u, d, p).tobytes() == _derivative(plant, x, u, d, p).tobytes()


def check_plant_drift_and_gain(plant: Plant) -> None:
    """q̈ of the derivative at d = 0 equals f(x) + G(x) u of ``drift_and_gain`` (eq. 1).

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    rng = np.random.default_rng(1)
    for x in _states(plant):
        u = rng.normal(scale=2.0, size=2)
        f, G = plant.drift_and_gain(np.ascontiguousarray(x[:4]), p)
        qdd = _derivative(plant, x, u, np.zeros(2), p)[2:4]
        expected = np.asarray(f) + np.asarray(G) @ u
        scale = max(1.0, float(np.max(np.abs(expected))))
        assert np.allclose(qdd, expected, rtol=RTOL, atol=RTOL * scale), (
            f"at x = {x}, u = {u}: derivative q̈ = {qdd}, f + G u = {expected}"
        )


def check_plant_gain_by_finite_differences(plant: Plant) -> None:
    """f is q̈ at u = 0 and G is ∂q̈/∂u by central differences of the derivative.

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    h = 1e-4
    for x in _states(plant, 10, seed=2):
        f, G = (np.asarray(a) for a in plant.drift_and_gain(np.ascontiguousarray(x[:4]), p))
        f_fd = _derivative(plant, x, np.zeros(2), np.zeros(2), p)[2:4]
        G_fd = np.empty((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            up = _derivative(plant, x, e, np.zeros(2), p)[2:4]
            down = _derivative(plant, x, -e, np.zeros(2), p)[2:4]
            G_fd[:, j] = (up - down) / (2 * h)
        scale = max(1.0, float(np.max(np.abs(G))))
        assert np.allclose(f, f_fd, rtol=RTOL, atol=RTOL * max(1.0, float(np.max(np.abs(f))))), (
            f"at x = {x}: f = {f}, q̈(u = 0) = {f_fd}"
        )
        assert np.allclose(G, G_fd, rtol=1e-5, atol=1e-5 * scale), (
            f"at x = {x}: G = {G}, finite differences {G_fd}"
        )
        assert abs(np.linalg.det(G)) > 0, f"G is singular at x = {x}"


def check_plant_disturbance_enters_linearly(plant: Plant) -> None:
    """The disturbance torques act on q̈ and linearly: q̈(d₁ + d₂) − q̈(0) is the sum of the
    two effects (to rounding), and a nonzero d changes q̈ (it reaches the plant).

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    p = plant.packed()
    rng = np.random.default_rng(4)
    for x in _states(plant, 10, seed=5):
        u = rng.normal(size=2)
        d1, d2 = rng.normal(size=2), rng.normal(size=2)
        base = _derivative(plant, x, u, np.zeros(2), p)[2:4]
        one = _derivative(plant, x, u, d1, p)[2:4] - base
        two = _derivative(plant, x, u, d2, p)[2:4] - base
        both = _derivative(plant, x, u, d1 + d2, p)[2:4] - base
        scale = max(1.0, float(np.max(np.abs(base))))
        assert np.allclose(both, one + two, rtol=RTOL, atol=RTOL * scale), (
            f"at x = {x}: q̈ is not linear in d ({both} against {one + two})"
        )
        assert np.max(np.abs(one)) > 0, f"at x = {x}: a disturbance torque changes nothing"


def check_plant_reference_within_bounds(plant: Plant) -> None:
    """The default reference stays inside the bounds and the fuzzy ranges of q, and x0 inside
    the bounds (the fuzzy ranges are not required of x0).

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    ref = plant.reference
    for i in range(2):
        a, c = abs(float(ref["amplitude"][i])), float(ref["offset"][i])
        low, high = c - a, c + a
        bounds = f"({plant.lower[i]:.3g}, {plant.upper[i]:.3g})"
        assert plant.lower[i] < low, f"reference q_d{i + 1} reaches {low:.3g}, below {bounds}"
        assert high < plant.upper[i], f"reference q_d{i + 1} reaches {high:.3g}, above {bounds}"
        lo, hi = plant.fuzzy_ranges[i]
        ranges = f"fuzzy_ranges [{lo:.3g}, {hi:.3g}]"
        assert lo <= low, f"reference q_d{i + 1} reaches {low:.3g}, below {ranges}"
        assert high <= hi, f"reference q_d{i + 1} reaches {high:.3g}, above {ranges}"
    x0 = plant.initial_state(plant.x0)
    inside = all(lo < v < hi for v, lo, hi in zip(x0, plant.lower, plant.upper, strict=True))
    assert inside, f"x0 = {x0} is outside the bounds"


def check_plant_linearises(plant: Plant) -> None:
    """python-control linearises it about the origin to finite A (4 × 4) and B (4 × 2).

    Parameters
    ----------
    plant : Plant
        The plant declaration under test.
    """
    from afsmc.plants.iosys import linearise_plant

    A, B = linearise_plant(plant)
    assert A.shape == (4, 4), f"A has shape {A.shape}, expected (4, 4)"
    assert B.shape == (4, 2), f"B has shape {B.shape}, expected (4, 2)"
    assert np.all(np.isfinite(A)), "A is not finite"
    assert np.all(np.isfinite(B)), "B is not finite"
    assert np.allclose(A[0:2, 2:4], np.eye(2)), f"A's kinematic block is {A[0:2, 2:4]}"
    assert math.isfinite(float(np.linalg.cond(B[2:4]))), "B's acceleration block is singular"


def yield_plant_checks(plant: Plant) -> Iterator[PlantCheck]:
    """Every check, in a fixed order.

    Parameters
    ----------
    plant : Plant
        The plant declaration to be checked (every check applies to every plant: the list
        does not depend on it).

    Yields
    ------
    callable
        A check: called with a plant, it returns None or raises :class:`AssertionError`.
    """
    yield check_plant_packs
    yield check_plant_mismatch_changes_parameters
    yield check_plant_kinematics
    yield check_plant_leaves_inputs_alone
    yield check_plant_derivative_is_deterministic
    yield check_plant_drift_and_gain
    yield check_plant_gain_by_finite_differences
    yield check_plant_disturbance_enters_linearly
    yield check_plant_reference_within_bounds
    yield check_plant_linearises


def check_plant(
    plant: Plant,
    *,
    expected_failed_checks: Mapping[str, str] | None = None,
    on_fail: str | None = "raise",
) -> list[CheckResult]:
    """Run every contract check on ``plant``.

    Parameters
    ----------
    plant : Plant
        The declaration to check.
    expected_failed_checks : mapping, optional
        ``{check_name: reason}`` of checks expected to fail (reported as ``"xfail"``).
    on_fail : {"raise", None}
        ``"raise"`` (default): raise the first unexpected failure; None: only report it.

    Returns
    -------
    list of CheckResult
        One per check, named after the plant.

    Raises
    ------
    TypeError
        If ``plant`` is not a :class:`~afsmc.plants.contract.Plant`.
    AssertionError
        With ``on_fail="raise"``, naming the plant and the failed check.
    ValueError
        If ``on_fail`` is neither ``"raise"`` nor None.
    """
    if not isinstance(plant, Plant):
        raise TypeError(f"check_plant: got {type(plant).__name__}, expected a Plant")
    checks = list(yield_plant_checks(plant))
    return run_checks(
        "check_plant",
        plant.name,
        f"plant {plant.name!r}",
        plant,
        checks,
        expected_failed_checks,
        on_fail,
    )
