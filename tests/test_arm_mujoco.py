"""An outside check of the two-link arm (afsmc/plants/arm_model.py): MuJoCo, on the same arm.

The MJCF below is written from the physical parameters (:class:`ArmParameters`), not from the
packed a1..a4. Both joints are hinges about the world's +z axis, so the arm moves in the
horizontal xy plane:

- ``link1`` hangs from the world at the origin on hinge ``q1``. Its centre of mass is at
  (lc1, 0, 0) in its own frame (on the link's axis, the body x axis), mass m1, inertia I1
  about z through the centre of mass.
- ``link2`` (link 2 and its payload as one rigid body, Slotine & Li's "equivalent payload") is
  a child of ``link1`` at (l1, 0, 0), the end of link 1, on hinge ``q2``. Its centre of mass is
  at lce (cos δe, −sin δe, 0) in its own frame, mass me, inertia Ie about z.

The sign: with angles counter-clockwise about +z, the arm's H12 = a2 + a3 cos q2 + a4 sin q2
is a2 + me l1 lce cos(q2 − δe), i.e. the payload's centre of mass lies δe *clockwise* of link
2's axis (at absolute angle q1 + q2 − δe). A model with the payload at +δe is a different arm
(H12 = a2 + a3 cos q2 − a4 sin q2), and the negative control below shows it is detected.

Inertia: MuJoCo needs a full (positive, triangle-inequality) principal inertia and refuses
tiny transverse components (``diaginertia="1e-12 1e-12 I"`` fails to compile with "inertia
must satisfy A + B >= C"). Each body therefore gets the inertia of a flat lamina in the xy
plane, diag(I/2, I/2, I), which satisfies the inequality with equality. The transverse
components have exactly no effect: both hinges are about z, the bodies' angular velocities
are along z only, so only the zz component enters the mass matrix and the bias forces (a test
below changes them by a factor 3 and sees no change in q̈ beyond rounding, < 1e-14).

No damping, armature, friction, joint limits or contact. Gravity is left on, −9.81 along z,
i.e. along the joint axes: it is perpendicular to the plane of motion and does no work (its
moment about z is exactly zero), which checks that the arm is horizontal.

Tolerances measured (MuJoCo 4.1, float64): the q̈ relative error ‖q̈_project − q̈_mujoco‖ /
‖q̈_mujoco‖ is at most 2e-14 (nominal arm) and 4e-14 (a second arm) over 1,000 random states
(|q| ≤ π, |q̇| ≤ 5, |τ| ≤ 20 N m), required < 1e-8; mj_fullM equals H(q) to 7e-16 and
qfrc_bias equals C q̇ to 6e-15 (relative to max(1, |C q̇|)). The negative controls give 1.4e-2
(Ie 1 % high) and 60 (payload at +δe), both required > 1e-5. A joint PD law (Kp = 50,
Kd = 10, fixed q_d) run 2 s at 1 ms with MuJoCo's RK4 (the law as two affine-bias actuators,
so it is re-evaluated at every RK4 stage like the numpy one) against classical RK4 on
``arm_model.acceleration`` at the same step: the angles agree to 4e-16 rad and the rates to
3e-15 rad/s (required 1e-8), far below RK4's own truncation error at that step (1.3e-9 rad,
4.5e-8 rad/s against a 0.1 ms run), so the two compute the same discrete map.

The test runs in CI (mujoco is in the ``test`` extra); it is skipped only outside CI when
mujoco is not installed.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from afsmc.plants import arm_model
from afsmc.plants.arm_model import ARM_NOMINAL, ArmParameters

mujoco = pytest.importorskip("mujoco") if not os.environ.get("CI") else __import__("mujoco")

TOLERANCE = 1e-8
"""Relative q̈ (and mass-matrix) agreement required of the project's kernels and MuJoCo."""
TRAJECTORY_TOLERANCE = 1e-8
"""Closed-loop joint angles (rad) and rates (rad/s) must agree to this along the 2 s run."""
KP, KD = 50.0, 10.0
Q_DESIRED = np.array([1.0, -0.5])
DT, T_END = 1e-3, 2.0

OTHER = ArmParameters(m1=1.7, l1=0.8, me=3.1, delta_e=-0.4, I1=0.2, lc1=0.35, Ie=0.4, lce=0.45)
"""A second arm, far from the nominal one (δe < 0 too), so no coincidence of values helps."""


def _mjcf(
    params: ArmParameters,
    ie_factor: float = 1.0,
    payload_sign: float = -1.0,
    transverse_factor: float = 1.0,
    pd: bool = False,
) -> str:
    """The arm in MJCF; ``payload_sign=+1`` puts the payload on the wrong side of link 2."""
    I1, Ie = params.I1, params.Ie * ie_factor
    t1, te = transverse_factor * I1 / 2.0, transverse_factor * Ie / 2.0
    cx = params.lce * math.cos(params.delta_e)
    cy = payload_sign * params.lce * math.sin(params.delta_e)
    actuators = ""
    if pd:  # force = Kp ctrl − Kp q − Kd q̇ with ctrl = q_d: the PD law, at every RK4 stage
        actuators = "\n".join(
            f'    <general joint="{j}" gainprm="{KP!r}"'
            f' biastype="affine" biasprm="0 {-KP!r} {-KD!r}"/>'
            for j in ("q1", "q2")
        )
        actuators = f"  <actuator>\n{actuators}\n  </actuator>"
    return f"""
<mujoco model="slotine-li-arm">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="{DT!r}" integrator="RK4">
    <flag contact="disable" frictionloss="disable"/>
  </option>
  <worldbody>
    <body name="link1">
      <joint name="q1" type="hinge" axis="0 0 1"/>
      <inertial pos="{params.lc1!r} 0 0" mass="{params.m1!r}"
                diaginertia="{t1!r} {t1!r} {I1!r}"/>
      <body name="link2" pos="{params.l1!r} 0 0">
        <joint name="q2" type="hinge" axis="0 0 1"/>
        <inertial pos="{cx!r} {cy!r} 0" mass="{params.me!r}"
                  diaginertia="{te!r} {te!r} {Ie!r}"/>
      </body>
    </body>
  </worldbody>
{actuators}
</mujoco>
"""


def _model(params: ArmParameters, **kwargs):
    model = mujoco.MjModel.from_xml_string(_mjcf(params, **kwargs))
    return model, mujoco.MjData(model)


def _random_states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (
            rng.uniform(-math.pi, math.pi, 2),
            rng.uniform(-5.0, 5.0, 2),
            rng.uniform(-20.0, 20.0, 2),
        )


def _mujoco_accelerations(model, data, n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    out = []
    for q, qd, tau in _random_states(n, seed):
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau
        mujoco.mj_forward(model, data)
        out.append((q, qd, tau, data.qacc.copy()))
    return out


def _worst_relative_error(
    params: ArmParameters, n: int = 1000, seed: int = 7, **mjcf_kwargs
) -> float:
    """max over random states and torques of ‖q̈_project − q̈_mujoco‖ / ‖q̈_mujoco‖."""
    model, data = _model(params, **mjcf_kwargs)
    p = params.as_array()
    worst = 0.0
    for q, qd, tau, qdd_mj in _mujoco_accelerations(model, data, n, seed):
        qdd = arm_model.acceleration(np.array([*q, *qd]), tau, np.zeros(2), p)
        worst = max(worst, float(np.linalg.norm(qdd - qdd_mj) / np.linalg.norm(qdd_mj)))
    return worst


@pytest.mark.parametrize("params", [ARM_NOMINAL, OTHER], ids=["nominal", "other"])
def test_arm_acceleration_equals_mujoco_at_random_states(params):
    worst = _worst_relative_error(params)
    assert worst < TOLERANCE, worst


def test_a_disturbance_enters_like_a_joint_torque():
    """acceleration(x, u, d) = MuJoCo's q̈ under the generalised force u + d."""
    model, data = _model(ARM_NOMINAL)
    p = ARM_NOMINAL.as_array()
    rng = np.random.default_rng(3)
    for q, qd, tau in _random_states(100, 4):
        d = rng.uniform(-5.0, 5.0, 2)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, qd, tau + d
        mujoco.mj_forward(model, data)
        qdd = arm_model.acceleration(np.array([*q, *qd]), tau, d, p)
        np.testing.assert_allclose(qdd, data.qacc, rtol=TOLERANCE, atol=TOLERANCE)


def test_a_one_percent_wrong_payload_inertia_fails_the_same_comparison():
    """Negative control: the comparison tells a 1 % error in Ie (it is ~1e-3, not 1e-8)."""
    worst = _worst_relative_error(ARM_NOMINAL, ie_factor=1.01)
    assert worst > 1e3 * TOLERANCE, worst


def test_the_payload_on_the_wrong_side_of_link_2_fails_the_same_comparison():
    """Negative control: the payload at +δe (counter-clockwise) is a different arm."""
    worst = _worst_relative_error(ARM_NOMINAL, payload_sign=+1.0)
    assert worst > 1e3 * TOLERANCE, worst


def test_the_transverse_inertia_components_have_no_effect():
    """The x, y principal inertias MuJoCo requires never enter the planar motion."""
    base = _model(ARM_NOMINAL)
    other = _model(ARM_NOMINAL, transverse_factor=3.0)
    for (*_, a), (*_, b) in zip(
        _mujoco_accelerations(*base, 200, 5), _mujoco_accelerations(*other, 200, 5), strict=True
    ):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14)


def test_mujoco_refuses_tiny_transverse_inertias():
    """Why the bodies carry a lamina's inertia rather than ~0 about x and y."""
    xml = _mjcf(ARM_NOMINAL).replace(
        f'diaginertia="{ARM_NOMINAL.I1 / 2!r} {ARM_NOMINAL.I1 / 2!r}', 'diaginertia="1e-12 1e-12'
    )
    with pytest.raises(ValueError, match="A \\+ B >= C"):
        mujoco.MjModel.from_xml_string(xml)


def _full_mass_matrix(model, data, out: np.ndarray) -> None:
    """mj_fullM across versions: (m, dst, d.qM) in MuJoCo 3, (m, d, dst) from MuJoCo 4."""
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, out, data.qM)
    else:
        mujoco.mj_fullM(model, data, out)


@pytest.mark.parametrize("params", [ARM_NOMINAL, OTHER], ids=["nominal", "other"])
def test_mass_matrix_and_bias_equal_mujoco(params):
    """mj_fullM is H(q); qfrc_bias is C(q, q̇) q̇ (gravity along the joint axes adds nothing)."""
    model, data = _model(params)
    p = params.as_array()
    full = np.zeros((model.nv, model.nv))
    for q, qd, _ in _random_states(200, 9):
        data.qpos[:], data.qvel[:] = q, qd
        mujoco.mj_forward(model, data)
        _full_mass_matrix(model, data, full)
        H = arm_model.mass_matrix(q, p)
        np.testing.assert_allclose(full, H, rtol=TOLERANCE, atol=TOLERANCE * np.abs(H).max())
        bias = arm_model.coriolis_matrix(q, qd, p) @ qd
        scale = max(1.0, float(np.abs(bias).max()))
        np.testing.assert_allclose(data.qfrc_bias, bias, rtol=0, atol=TOLERANCE * scale)


def _pd(x: np.ndarray) -> np.ndarray:
    return -KP * (x[0:2] - Q_DESIRED) - KD * x[2:4]


def _numpy_rk4(x0: np.ndarray, p: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Classical RK4 on ẋ = (q̇, q̈(x, τ_PD(x))), the torque re-evaluated at every stage."""
    zero = np.zeros(2)

    def rhs(x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[2:4], arm_model.acceleration(x, _pd(x), zero, p)])

    out = np.empty((steps + 1, 4))
    out[0] = x = x0.copy()
    for k in range(steps):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * dt * k1)
        k3 = rhs(x + 0.5 * dt * k2)
        k4 = rhs(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[k + 1] = x
    return out


def test_a_closed_loop_pd_run_matches_mujoco():
    """τ = −Kp (q − q_d) − Kd q̇ for 2 s at 1 ms, MuJoCo RK4 against numpy RK4: the same path."""
    x0 = np.array([-1.2, 1.8, 2.0, -3.0])
    steps = round(T_END / DT)
    model, data = _model(ARM_NOMINAL, pd=True)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    data.qpos[:], data.qvel[:], data.ctrl[:] = x0[0:2], x0[2:4], Q_DESIRED
    mj = np.empty((steps + 1, 4))
    mj[0] = x0
    for k in range(steps):
        mujoco.mj_step(model, data)
        mj[k + 1, 0:2], mj[k + 1, 2:4] = data.qpos, data.qvel
    assert data.time == pytest.approx(T_END)

    ours = _numpy_rk4(x0, ARM_NOMINAL.as_array(), DT, steps)
    assert np.abs(ours[:, 0:2] - x0[0:2]).max() > 1.0  # it moved a long way
    assert np.abs(ours[-1, 0:2] - Q_DESIRED).max() < 0.25  # and is closing in on q_d
    np.testing.assert_allclose(mj, ours, rtol=0, atol=TRAJECTORY_TOLERANCE)

    # The agreement is of the discrete maps, not of two accurate solutions: RK4's own error
    # at 1 ms (against 0.1 ms) is much larger than the MuJoCo/numpy difference.
    fine = _numpy_rk4(x0, ARM_NOMINAL.as_array(), DT / 10, 10 * steps)[::10]
    assert np.abs(fine - ours).max() > 100 * np.abs(mj - ours).max()
