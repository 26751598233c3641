"""An outside check of the rigid-rod plant (afsmc/rigid_plant.py): MuJoCo, on the same system.

The MJCF below is the carriage and the rod: two slide joints (x, y) carry a body with two
nested hinges, α about the world's +Y axis, then β about the (rotated) −X axis. The rod's
direction is then n = R_y(α) R_x(−β) e_z = (sin α cos β, sin β, cos α cos β), so

    q1 = α,   q2 = atan(tan β / cos α)        (tan q1 = n_x/n_z, tan q2 = n_y/n_z),

and inversely β = atan(cos q1 tan q2). Generalised velocities and accelerations map by the
chain rule of q = φ(α, β): q̇ = Φ (α̇, β̇) with Φ = ∂φ/∂(α, β), and
q̈ = Φ (α̈, β̈) + Σ_jk ∂²φ/∂θ_j∂θ_k θ̇_j θ̇_k; a torque d on q is the torque Φᵀ d on (α, β)
(virtual work). The rod: mass m1 at l along n, inertia diag(m1 l²/3, m1 l²/3, ε) about its
centre of mass (MuJoCo refuses exactly zero about the axis; ε = 1e-12 kg·m² moves q̈ by about
1e-10), no damping, friction, armature or contact, gravity −9.81 along z. The carriage forces
u1, u2 are generalised forces on the slides. MuJoCo's mj_forward gives the accelerations of
all four joints; the project's kernels must agree to 1e-8 relative at 1,000 random states and
along a 1 s free trajectory, and a model with a 1 % wrong inertia must not.

The test runs in CI (mujoco is in the ``test`` extra); it is skipped only outside CI when
mujoco is not installed.
"""

from __future__ import annotations

import os

import numba
import numpy as np
import pytest
import sympy as sp

from afsmc import rigid_plant
from afsmc.controller import Controller
from afsmc.plant import NOMINAL, PendulumParameters
from study.sim.simulator import SimulationSettings, simulate

mujoco = pytest.importorskip("mujoco") if not os.environ.get("CI") else __import__("mujoco")

TOLERANCE = 1e-8
EPSILON_INERTIA = 1e-12


def _mjcf(params: PendulumParameters, inertia_factor: float = 1.0) -> str:
    m0, m1, l, g = params.m0, params.m1, params.l, params.g
    transverse = inertia_factor * m1 * l * l / 3.0
    return f"""
<mujoco model="carriage-rod">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 {-g!r}" timestep="1e-4" integrator="RK4">
    <flag contact="disable" frictionloss="disable"/>
  </option>
  <worldbody>
    <body name="carriage">
      <joint name="xc" type="slide" axis="1 0 0"/>
      <joint name="yc" type="slide" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{m0!r}" diaginertia="1 1 1"/>
      <body name="rod">
        <joint name="alpha" type="hinge" axis="0 1 0"/>
        <joint name="beta" type="hinge" axis="-1 0 0"/>
        <inertial pos="0 0 {l!r}" mass="{m1!r}"
                  diaginertia="{transverse!r} {transverse!r} {EPSILON_INERTIA!r}"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@numba.njit
def _no_force(t, dt, x, r, z, p, u, diag):
    u[0] = 0.0
    u[1] = 0.0
    return 0


class _Free(Controller):
    """No force: the free carriage and rod."""

    name = "free"
    kernel = staticmethod(_no_force)

    def __init__(self) -> None:
        self._packed = np.zeros(1)

    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        return np.zeros(1)


class _Charts:
    """q = φ(α, β) and its inverse, with the chain-rule maps (derived symbolically here)."""

    def __init__(self) -> None:
        a, b, ad, bd = sp.symbols("a b ad bd", real=True)
        q1, q2 = sp.symbols("q1 q2", real=True)
        phi = sp.Matrix([a, sp.atan(sp.tan(b) / sp.cos(a))])
        theta, theta_dot = sp.Matrix([a, b]), sp.Matrix([ad, bd])
        Phi = phi.jacobian(theta)
        curvature = sp.Matrix(
            [(theta_dot.T * sp.hessian(phi[i], theta) * theta_dot)[0] for i in range(2)]
        )
        self.Phi = sp.lambdify((a, b), Phi, "numpy")
        self.curvature = sp.lambdify((a, b, ad, bd), curvature, "numpy")
        self.beta = sp.lambdify((q1, q2), sp.atan(sp.cos(q1) * sp.tan(q2)), "numpy")

    def to_hinges(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        theta = np.array([q[0], float(self.beta(q[0], q[1]))])
        Phi = np.array(self.Phi(*theta), dtype=float)
        return theta, np.linalg.solve(Phi, qd)

    def to_paper(
        self, theta: np.ndarray, theta_dot: np.ndarray, theta_ddot: np.ndarray | None = None
    ) -> tuple[np.ndarray, ...]:
        Phi = np.array(self.Phi(*theta), dtype=float)
        q = np.array([theta[0], np.arctan(np.tan(theta[1]) / np.cos(theta[0]))])
        qd = Phi @ theta_dot
        if theta_ddot is None:
            return q, qd
        curvature = np.array(self.curvature(*theta, *theta_dot), dtype=float).ravel()
        return q, qd, Phi @ theta_ddot + curvature

    def torque(self, theta: np.ndarray, d: np.ndarray) -> np.ndarray:
        return np.array(self.Phi(*theta), dtype=float).T @ d


@pytest.fixture(scope="module")
def charts() -> _Charts:
    return _Charts()


def _model(params: PendulumParameters, inertia_factor: float = 1.0):
    model = mujoco.MjModel.from_xml_string(_mjcf(params, inertia_factor))
    return model, mujoco.MjData(model)


def _worst_relative_error(
    charts: _Charts,
    params: PendulumParameters,
    inertia_factor: float = 1.0,
    n: int = 1000,
    seed: int = 11,
) -> float:
    """max over random states of ‖a_project − a_mujoco‖ / ‖a_mujoco‖, a = (q̈1, q̈2, ẍc, ÿc)."""
    model, data = _model(params, inertia_factor)
    p = params.as_array()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        q = rng.uniform(-1.0, 1.0, 2)
        qd = rng.uniform(-2.0, 2.0, 2)
        carriage = rng.uniform(-3.0, 3.0, 4)
        u, d = rng.uniform(-20.0, 20.0, 2), rng.uniform(-1.0, 1.0, 2)
        theta, theta_dot = charts.to_hinges(q, qd)
        data.qpos[:] = [carriage[0], carriage[1], *theta]
        data.qvel[:] = [carriage[2], carriage[3], *theta_dot]
        data.qfrc_applied[:] = [u[0], u[1], *charts.torque(theta, d)]
        mujoco.mj_forward(model, data)
        _, _, qdd_mj = charts.to_paper(theta, theta_dot, data.qacc[2:4].copy())
        a_mj = np.array([*qdd_mj, data.qacc[0], data.qacc[1]])
        qdd = rigid_plant.acceleration(np.array([*q, *qd]), u, d, p)
        ac = rigid_plant.carriage_acceleration_scalar(*q, *qd, *qdd, *u, p)
        a = np.array([*qdd, *ac])
        worst = max(worst, float(np.linalg.norm(a - a_mj) / np.linalg.norm(a_mj)))
    return worst


@pytest.mark.parametrize(
    "params", [NOMINAL, PendulumParameters(2.0, 0.3, 0.8, 9.81)], ids=["nominal", "other"]
)
def test_rigid_plant_equals_mujoco_at_random_states(charts, params):
    assert _worst_relative_error(charts, params) < TOLERANCE


def test_a_one_percent_wrong_inertia_fails_the_same_comparison(charts):
    """Negative control: the comparison can tell a 1 % inertia error (it is ~1e-3, not 1e-8)."""
    worst = _worst_relative_error(charts, NOMINAL, inertia_factor=1.01)
    assert worst > 1e3 * TOLERANCE


def test_the_chart_maps_invert_each_other(charts):
    rng = np.random.default_rng(2)
    for _ in range(50):
        q, qd = rng.uniform(-1.2, 1.2, 2), rng.uniform(-2, 2, 2)
        theta, theta_dot = charts.to_hinges(q, qd)
        q_back, qd_back = charts.to_paper(theta, theta_dot)
        np.testing.assert_allclose(q_back, q, atol=1e-14)
        np.testing.assert_allclose(qd_back, qd, rtol=1e-12, atol=1e-13)


def test_mujoco_rod_direction_is_the_chart(charts):
    """MuJoCo's rod axis (its body's z column) is n = (t1, t2, 1)/ρ with t_i = tan q_i."""
    model, data = _model(NOMINAL)
    q = np.array([0.4, -0.7])
    theta, _ = charts.to_hinges(q, np.zeros(2))
    data.qpos[:] = [0.0, 0.0, *theta]
    mujoco.mj_forward(model, data)
    n = data.xmat[model.body("rod").id].reshape(3, 3)[:, 2]
    t = np.tan(q)
    np.testing.assert_allclose(n, np.array([t[0], t[1], 1.0]) / np.sqrt(1 + t @ t), atol=1e-14)


def test_a_free_trajectory_matches_mujoco(charts):
    """1 s from q(0) = (0.02, −0.015) at rest (it swings out to |q| ≈ 0.8): both integrate
    with RK4 at 0.1 ms, MuJoCo in (α, β), the project in (q1, q2); the states agree."""
    model, data = _model(NOMINAL)
    q0 = np.array([0.02, -0.015])
    theta, _theta_dot = charts.to_hinges(q0, np.zeros(2))
    data.qpos[:] = [0.0, 0.0, *theta]
    data.qvel[:] = 0.0
    steps = 10_000
    for _ in range(steps):
        mujoco.mj_step(model, data)
    q_mj, qd_mj = charts.to_paper(data.qpos[2:4].copy(), data.qvel[2:4].copy())
    mj = np.array([*q_mj, *qd_mj, data.qpos[0], data.qpos[1], data.qvel[0], data.qvel[1]])

    ours = simulate(
        _Free(),
        x0=(*q0, 0.0, 0.0),
        plant_model="rigid",
        settings=SimulationSettings(T=1.0, Ts=1e-4),
    )
    assert ours.success
    final = np.array([*ours.states[-1], *ours.carriage[-1]])
    assert np.abs(final[0:2]).max() > 0.5  # it moved a long way
    np.testing.assert_allclose(final, mj, rtol=TOLERANCE, atol=TOLERANCE)
