"""The sampled AFSMC and LQR loops as a python-control user writes them: numpy, no numba.

``afsmc-study bench`` (d) times :func:`control.input_output_response` on the closed loop a
control engineer would build with python-control alone, from the paper and this package's
plant model:

* the plant: :func:`afsmc.plant_iosys.plant_nlsys` (the package's python-control model of
  the pendulum and carriage), discretised by one classical RK4 step of Ts written in numpy
  around its ``updfcn`` (python-control has no zero-order-hold discretisation of a nonlinear
  system, so a sampled loop needs this step);
* the controller: its law in numpy, vectorised over the rule base (:class:`NumpyAFSMC`, the
  steps of :mod:`afsmc.adaptive`: memberships, ξ, f̂ and Ĝ, û_eq, hitting control and blend,
  the adaptive laws with projection and the Ĝ guard) or the LQR's two dot products
  (:class:`NumpyLQR`), with its design values read from the registered controller's packed
  parameters, so both loops compute what ``simulate`` computes, to rounding.

It is the measurement the speed issue quotes ("a python-control user's nlsys + interconnect +
input_output_response of the same closed loop"). :mod:`study.bench.python_control` times the
harder case for this engine: python-control driving this project's compiled kernel and RK4.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from afsmc.adaptive import AdaptiveFuzzySlidingMode
from afsmc.adaptive_layout import AFSMC_LAYOUT
from afsmc.controller import Controller
from afsmc.plant import NOMINAL, PendulumParameters
from afsmc.plant_iosys import plant_nlsys
from afsmc.sliding import BLEND_SURFACE
from baselines.lqr import LAYOUT as LQR_LAYOUT
from baselines.lqr import LinearQuadraticRegulator

__all__ = ["NumpyAFSMC", "NumpyLQR", "numpy_law", "rk4_plant_step"]

Law = Callable[[float, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
"""(t, z, x, r) → (u, z_next): one sample of a controller."""


def rk4_plant_step(
    plant: PendulumParameters = NOMINAL, Ts: float = 1e-3
) -> Callable[[float, np.ndarray, np.ndarray], np.ndarray]:
    """x_k+1 = one classical RK4 step of Ts of the plant's python-control model, u held.

    Parameters
    ----------
    plant : PendulumParameters
        The true plant (the paper's model with the carriage, no disturbance).
    Ts : float
        Sample period, s.

    Returns
    -------
    callable
        ``step(t, x, u)`` of the 8-state x.
    """
    rhs = plant_nlsys(plant, carriage=True).updfcn

    def step(t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        k1 = rhs(t, x, u, {})
        k2 = rhs(t + Ts / 2, x + Ts / 2 * k1, u, {})
        k3 = rhs(t + Ts / 2, x + Ts / 2 * k2, u, {})
        k4 = rhs(t + Ts, x + Ts * k3, u, {})
        return x + Ts / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    return step


class NumpyLQR:
    """u = B_q⁻¹ (ÿ_d − A_q y_d − A_v ẏ_d) + K (x_d − x), from an LQR's packed gains.

    Parameters
    ----------
    controller : LinearQuadraticRegulator
        The registered LQR whose packed gains (K, B_q⁻¹ and A_q, A_v) it uses.
    """

    def __init__(self, controller: LinearQuadraticRegulator) -> None:
        head = LQR_LAYOUT.unpack(controller.parameters())
        self.K = np.reshape(head["K"], (2, 4))
        self.B_inv = np.reshape(head["B_inv"], (2, 2))
        self.A_acc = np.reshape(head["A_acc"], (2, 4))

    def __call__(
        self, t: float, z: np.ndarray, x: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        feedforward = self.B_inv @ (r[4:6] - self.A_acc @ r[0:4])
        return feedforward + self.K @ (r[0:4] - x[0:4]), z


class NumpyAFSMC:
    """The AFSMC's sample (steps 1–5 of :mod:`afsmc.adaptive`) in numpy over the rule base.

    Parameters
    ----------
    controller : AdaptiveFuzzySlidingMode
        The registered controller whose design values, grid and initial consequents it uses.
    Ts : float
        Sample period (the adaptive laws' Euler step), s.
    """

    def __init__(self, controller: AdaptiveFuzzySlidingMode, Ts: float) -> None:
        head = AFSMC_LAYOUT.unpack(controller.parameters())
        self.head = {k: np.asarray(v) for k, v in head.items()}
        self.centres = controller.grid.centre_array  # (4, n_sets)
        self.widths = controller.grid.width_array
        self.n = controller.grid.n_rules
        self.Ts = Ts

    def basis(self, x: np.ndarray) -> np.ndarray:
        """ξ(x) of eq. 19: the product of the four memberships per rule, normalised."""
        mu = np.exp(-0.5 * ((x[0:4, None] - self.centres) / self.widths) ** 2)  # eq. 17
        products = np.einsum("a,b,c,d->abcd", *mu).ravel()
        return products / products.sum()

    def __call__(
        self, t: float, z: np.ndarray, x: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        h, n, Ts = self.head, self.n, self.Ts
        integral, theta, w = z[0:2], z[2 : 2 + 2 * n].reshape(2, n), z[2 + 2 * n :].reshape(4, n)
        e, e_dot = r[0:2] - x[0:2], r[2:4] - x[2:4]
        s = e_dot + h["alpha1"] * e + h["alpha2"] * integral  # eq. 5
        rho = h["alpha1"] * e_dot + h["alpha2"] * e  # eq. 6
        xi = self.basis(x)
        f_hat = theta @ xi  # eq. 22
        G_hat = (w @ xi).reshape(2, 2)  # eq. 23
        if not abs(np.linalg.det(G_hat)) > 1e-12:
            raise RuntimeError(f"afsmc: singular Ĝ at t = {t:.6g} s")
        G_inv = np.linalg.inv(G_hat)
        u_eq = G_inv @ (r[4:6] - f_hat + rho + h["K"] * h["eta"] * np.sign(s))
        u = u_eq
        if h["hitting"] > 0:  # eq. 26, blended by μ_NZ(s) (eqs. 31–33)
            g_max = h["g_max"].reshape(2, 2)
            bound = h["f_max"] + np.abs(r[4:6]) + np.abs(rho) + g_max @ np.abs(u_eq)
            u_h = np.sign(s) * bound
            m = 1.0 - np.exp(-((s / h["blend_width"]) ** 2))
            if int(h["blend"]) == BLEND_SURFACE:
                u = u_eq + G_inv @ (m * u_h)
            else:
                u = u_eq + m * (G_inv @ u_h)
        theta_next = np.clip(
            theta - Ts * (h["gamma"] * s)[:, None] * xi, -h["theta_bound"], h["theta_bound"]
        )  # eqs. 24, 20
        w_step = -Ts * (h["beta"] * np.outer(s, u_eq).ravel())[:, None] * xi  # eq. 25
        w_next = np.clip(w + w_step, -h["w_bound"], h["w_bound"])  # eq. 21
        if abs(np.linalg.det((w_next @ xi).reshape(2, 2))) < h["det_min"]:
            w_next = w  # the Ĝ guard rejects the update
        z_next = np.concatenate([integral + Ts * e, theta_next.ravel(), w_next.ravel()])
        return u, z_next


def numpy_law(controller: Controller, Ts: float) -> Law:
    """The numpy law of ``controller`` (an AFSMC or an LQR, as registered).

    Parameters
    ----------
    controller : Controller
        An :class:`~afsmc.adaptive.AdaptiveFuzzySlidingMode` or a
        :class:`~baselines.lqr.LinearQuadraticRegulator`.
    Ts : float
        Sample period, s (the AFSMC's Euler step; the LQR does not use it).

    Returns
    -------
    Law
        ``law(t, z, x, r)`` → ``(u, z_next)``: a :class:`NumpyAFSMC` or a :class:`NumpyLQR`.

    Raises
    ------
    TypeError
        For any other controller (the bench times these two).
    """
    if isinstance(controller, AdaptiveFuzzySlidingMode):
        return NumpyAFSMC(controller, Ts)
    if isinstance(controller, LinearQuadraticRegulator):
        return NumpyLQR(controller)
    raise TypeError(f"numpy_law: got {type(controller).__name__}, expected the AFSMC or the LQR")
