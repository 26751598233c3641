"""The box the sta-smc closed loop visits, and whether its gains are certified over it.

The sta-smc gains (:mod:`baselines.super_twisting`) come from a perturbation-rate bound L
computed over an assumed box of (|q|, |q̇|, |q̈|). This module measures the box the closed
loop actually visits — max_k |q_i,k|, |q̇_i,k| and |q̈_i,k| with q̈_k = (q̇_k+1 − q̇_k) / Ts,
the mean acceleration over sample k, over the whole run and over its tail (t ≥ T/2) — on a
subset of the default study's scenarios (:data:`MASSES` × :data:`DISTURBANCE_KINDS` ×
:data:`INITIAL_ANGLES`: on the default study's sta-smc runs its box equals that of all 150),
rounds it up to two significant digits (a box containing it), computes L over it
(:func:`~baselines.super_twisting.perturbation_rate_bound`, same family and disturbance
terms as the design) and evaluates Levant's condition and the Moreno–Osorio certificate
(:mod:`baselines.sta_lyapunov`) for the gains.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from afsmc.registry import make_controller
from baselines.matched_gain import measure_family
from baselines.sta_lyapunov import moreno_osorio_rate_limit
from baselines.super_twisting import levant_rate_limit, perturbation_rate_bound
from study.config.study_config import load_config
from study.design.scenarios import RunSpec, expand_runs
from study.run.execution import simulate_spec
from study.sim.result import SimulationResult

__all__ = [
    "DISTURBANCE_KINDS",
    "INITIAL_ANGLES",
    "MASSES",
    "Box",
    "BoxCheck",
    "box_scenarios",
    "check_box",
    "measure_box",
    "visited_boxes",
]

MASSES = (0.5, 1.0, 2.0)
"""Pendulum-mass factors of the subset."""
DISTURBANCE_KINDS = ("none", "step", "sinusoid", "impulse")
"""Disturbance kinds of the subset (the default study's one of each)."""
INITIAL_ANGLES = ((0.2, 0.2), (0.4, -0.4), (0.6, -0.6))
"""Initial angles of the subset, rad; (0.6, −0.6) sets the whole-run box."""


@dataclass(frozen=True)
class Box:
    """Bounds |q_i| ≤ q, |q̇_i| ≤ qdot, |q̈_i| ≤ qddot (rad, rad/s, rad/s²).

    Attributes
    ----------
    q : float
        Bound on both angles, rad.
    qdot : float
        Bound on both angular rates, rad/s.
    qddot : float
        Bound on both angular accelerations, rad/s².
    """

    q: float
    qdot: float
    qddot: float

    def rounded_up(self) -> Box:
        """The box with each bound rounded up to two significant digits (it contains self)."""

        def up(x: float) -> float:
            scale = 10.0 ** (math.floor(math.log10(x)) - 1)
            return round(math.ceil(x / scale - 1e-9) * scale, 12)

        return Box(up(self.q), up(self.qdot), up(self.qddot))

    def union(self, other: Box) -> Box:
        """The smallest box containing both."""
        return Box(max(self.q, other.q), max(self.qdot, other.qdot), max(self.qddot, other.qddot))


@dataclass(frozen=True)
class BoxCheck:
    """The conditions for gains (k1, k2) over a box.

    Attributes
    ----------
    box : Box
    L : float
        :func:`~baselines.super_twisting.perturbation_rate_bound` over the box.
    beta : float
        β of :func:`~baselines.matched_gain.measure_family` over the box (Γm = 1 − β,
        ΓM = 1 + β).
    levant_limit : float
        The largest L Levant's condition accepts for the gains
        (:func:`~baselines.super_twisting.levant_rate_limit`).
    mo_limit : float
        The largest L the Moreno–Osorio certificate accepts for the gains
        (:func:`~baselines.sta_lyapunov.moreno_osorio_rate_limit`).
    """

    box: Box
    L: float
    beta: float
    levant_limit: float
    mo_limit: float

    @property
    def levant_holds(self) -> bool:
        """Levant's condition holds over the box."""
        return self.levant_limit > self.L

    @property
    def mo_holds(self) -> bool:
        """The Moreno–Osorio certificate holds over the box."""
        return self.mo_limit > self.L


def check_box(k1: float, k2: float, box: Box) -> BoxCheck:
    """Levant's condition and the Moreno–Osorio certificate for (k1, k2) over ``box``.

    Parameters
    ----------
    k1, k2 : float
        STA gains.
    box : Box
        The box (its bounds > 0).

    Returns
    -------
    BoxCheck
    """
    L = perturbation_rate_bound(box.qddot, q_max=box.q, qdot_max=box.qdot)
    beta = measure_family(box.q, box.qdot).beta
    return BoxCheck(
        box=box,
        L=L,
        beta=beta,
        levant_limit=levant_rate_limit(k1, k2, 1.0 - beta, 1.0 + beta),
        mo_limit=moreno_osorio_rate_limit(k1, k2, 1.0 - beta),
    )


def box_scenarios(config: str = "default") -> list[RunSpec]:
    """The sta-smc runs of ``config`` in the subset :data:`MASSES` × … × :data:`INITIAL_ANGLES`.

    Only the noise-free runs are kept.

    Parameters
    ----------
    config : str, optional
        A study config: a path or the name of a bundled config (default ``"default"``,
        :func:`study.config.study_config.load_config`).

    Returns
    -------
    list of RunSpec
        The runs of controller ``sta-smc`` whose pendulum-mass factor, disturbance kind and
        initial angles are in the subset, in the config's order.
    """
    return [
        spec
        for spec in expand_runs(load_config(config))
        if spec.controller.name == "sta-smc"
        and spec.scenario.mass.m1 in MASSES
        and dict(spec.scenario.disturbance.spec).get("kind", "none") in DISTURBANCE_KINDS
        and tuple(spec.scenario.q0) in INITIAL_ANGLES
        and spec.scenario.noise.q == 0
        and spec.scenario.noise.qdot == 0
    ]


def measure_box(result: SimulationResult, start: float = 0.0) -> Box:
    """The box a run visits from ``start`` on (s): max |q|, |q̇| and |q̈| (module docstring).

    Parameters
    ----------
    result : SimulationResult
        A run that succeeded.
    start : float, optional
        Start of the window, s (default 0: the whole run); the samples with t ≥ ``start``
        count.

    Returns
    -------
    Box
        The largest |q_i|, |q̇_i| and |q̈_i| over the window and both angles (not rounded).

    Raises
    ------
    ValueError
        If the run failed (its box is not that of a closed loop that held).
    """
    if not result.success:
        raise ValueError(
            f"measure_box.result: got a failed run ({result.message}), expected one that succeeded"
        )
    t, x = result.time, result.states
    Ts = float(t[1] - t[0])
    window = t >= start
    qddot = np.diff(x[:, 2:4], axis=0) / Ts
    return Box(
        float(np.max(np.abs(x[window, 0:2]))),
        float(np.max(np.abs(x[window, 2:4]))),
        float(np.max(np.abs(qddot[window[:-1]]))),
    )


def visited_boxes(gains: str = "levant", specs: Sequence[RunSpec] | None = None) -> dict[str, Box]:
    """The boxes the sta-smc closed loop with the gain rule ``gains`` visits on ``specs``.

    Parameters
    ----------
    gains : {"levant", "moreno-osorio"}
        The gain rule of :class:`~baselines.super_twisting.STAParameters`.
    specs : sequence of RunSpec, optional
        The scenarios (default :func:`box_scenarios`); their controller entry is replaced by
        sta-smc with ``gains``.

    Returns
    -------
    dict
        ``"run"``: the whole run, ``"tail"``: t ≥ T/2, ``"paper"``: the whole run from the
        paper's q(0) = (0.2, 0.2) (absent if no spec starts there).

    Raises
    ------
    ValueError
        If a run fails.
    """
    specs = box_scenarios() if specs is None else specs
    controller = make_controller("sta-smc", gains=gains)
    boxes: dict[str, Box] = {}
    for spec in specs:
        result = simulate_spec(controller, spec)
        found = {"run": measure_box(result), "tail": measure_box(result, spec.T / 2)}
        if tuple(spec.scenario.q0) == (0.2, 0.2):
            found["paper"] = found["run"]
        for key, box in found.items():
            boxes[key] = boxes[key].union(box) if key in boxes else box
    return boxes
