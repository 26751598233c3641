"""What the fuzzy systems learn: f̂ against f and Ĝ against G along the paper's §6 case.

:func:`replay` simulates the AFSMC, then runs its kernel again over the recorded samples
(x_k, r_k) — deterministic and noise-free, so the replay reproduces the controller's state
z(t) exactly (checked against the stored diagnostic ‖θ − θ0‖ and u) — and evaluates, before
each update, f̂ = θᵀξ(x) (eq. 22) and Ĝ = [w_ijᵀξ(x)] (eq. 23) against the true plant's f and
G (:func:`afsmc.plant.drift_and_gain`). :func:`width_sweep` repeats it for membership widths
σ with the adaptation gains scaled so that γ‖ξ‖² (the effective gain on f̂; ‖ξ‖² averaged
over the paper run's states) matches that of σ = 1 at ``reference_scale`` × the paper's
gains, on the nominal and a mismatched plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from afsmc.adaptive import AdaptiveFuzzySlidingMode, make_afsmc
from afsmc.controller import N_DIAGNOSTICS
from afsmc.plant import NOMINAL, PendulumParameters, drift_and_gain
from study.sim.simulator import SimulationSettings, simulate

__all__ = ["Replay", "afsmc", "paper_trajectory", "replay", "width_sweep", "xi_norm2"]

PAPER_X0 = (0.2, 0.2, 0.0, 0.0)


@dataclass
class Replay:
    """Time series of a replayed run: t, f, f̂ (n, 2), G, Ĝ (n, 2, 2), and the run's metrics.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times of the kept samples, s.
    f : ndarray, shape (n, 2)
        The true plant's drift f(x).
    f_hat : ndarray, shape (n, 2)
        The controller's estimate f̂ = θᵀξ(x), before the update at that sample.
    G : ndarray, shape (n, 2, 2)
        The true plant's input gain G(x).
    G_hat : ndarray, shape (n, 2, 2)
        The controller's estimate Ĝ = [w_ijᵀξ(x)], before the update at that sample.
    tail_rms : float
        RMS of the tracking error of both angles over t ≥ T/2, rad (NaN if the run failed).
    success : bool
        Whether the simulated run succeeded.
    max_replay_error : float
        Largest |u_replay − u_sim| and |‖θ − θ0‖ difference| (0 when the replay reproduces
        the run).
    """

    t: np.ndarray
    f: np.ndarray
    f_hat: np.ndarray
    G: np.ndarray
    G_hat: np.ndarray
    tail_rms: float
    success: bool
    max_replay_error: float

    def relative_error(self) -> np.ndarray:
        """RMS(f_i − f̂_i) / RMS(f_i) over the run, per output i."""
        return np.sqrt(np.mean((self.f - self.f_hat) ** 2, axis=0) / np.mean(self.f**2, axis=0))

    def relative_gain_error(self) -> float:
        """RMS ‖G − Ĝ‖_F / RMS ‖G‖_F over the run."""
        d = np.sum((self.G - self.G_hat) ** 2, axis=(1, 2))
        return float(np.sqrt(np.mean(d) / np.mean(np.sum(self.G**2, axis=(1, 2)))))

    def gain_drift(self) -> float:
        """RMS ‖Ĝ − Ĝ₀‖_F / ‖Ĝ₀‖_F over the run, Ĝ₀ the estimate at its first sample (how far
        the adaptation moves Ĝ from where it started; 0 when it never moves)."""
        start = self.G_hat[0]
        d = np.sum((self.G_hat - start) ** 2, axis=(1, 2))
        return float(np.sqrt(np.mean(d) / np.sum(start**2)))


def afsmc(**overrides: Any) -> AdaptiveFuzzySlidingMode:
    """:func:`afsmc.adaptive.make_afsmc` typed as the AFSMC (the registry types it Controller).

    Parameters
    ----------
    **overrides
        :class:`afsmc.AFSMCParameters` fields by name (and ``membership_width``), passed to
        :func:`afsmc.adaptive.make_afsmc`.

    Returns
    -------
    AdaptiveFuzzySlidingMode
        The controller.
    """
    controller = make_afsmc(**overrides)
    assert isinstance(controller, AdaptiveFuzzySlidingMode)
    return controller


def xi_norm2(controller: AdaptiveFuzzySlidingMode, x: np.ndarray | None = None) -> float:
    """Mean ‖ξ(x)‖² of the controller's fuzzy basis over the rows of ``x`` (default x = 0).

    Parameters
    ----------
    controller : AdaptiveFuzzySlidingMode
    x : ndarray, shape (4,) or (n, 4), optional
        State(s); default the origin.

    Returns
    -------
    float
    """
    xi = np.atleast_2d(controller.grid.basis(np.zeros(4) if x is None else x))
    return float(np.mean(np.sum(xi**2, axis=1)))


def paper_trajectory(T: float = 20.0, every: int = 100) -> np.ndarray:
    """States of the AFSMC's paper run (nominal plant), every ``every``-th sample.

    The run starts from the paper's x(0) = (0.2, 0.2, 0, 0) with Ts = 1 ms.

    Parameters
    ----------
    T : float, optional
        Duration, s (default 20).
    every : int, optional
        Keep every ``every``-th sample (default 100).

    Returns
    -------
    ndarray, shape (m, 4)
        The kept states (q1, q2, q̇1, q̇2), rad and rad/s, C-contiguous.
    """
    run = simulate(afsmc(), NOMINAL, PAPER_X0, settings=SimulationSettings(T=T, Ts=1e-3))
    return np.ascontiguousarray(run.states[::every])


def replay(
    controller: AdaptiveFuzzySlidingMode,
    plant: PendulumParameters = NOMINAL,
    T: float = 20.0,
    every: int = 10,
) -> Replay:
    """Simulate ``controller`` on ``plant`` from the paper's x(0), then replay its kernel.

    Parameters
    ----------
    controller : AdaptiveFuzzySlidingMode
    plant : PendulumParameters
        The true plant.
    T : float
        Duration, s (Ts = 1 ms).
    every : int
        Keep every ``every``-th sample in the returned series.

    Returns
    -------
    Replay
        ``max_replay_error`` is the largest |u_replay − u_sim| and |‖θ − θ0‖ difference| (0
        when the replay reproduces the run).
    """
    settings = SimulationSettings(T=T, Ts=1e-3)
    run = simulate(controller, plant, PAPER_X0, settings=settings)
    n = run.inputs.shape[0] if run.success else round(run.t_fail / 1e-3)
    p, kernel = controller.parameters(), controller.kernel
    z = controller.initial_state(np.asarray(PAPER_X0, float))
    u, diag = np.zeros(2), np.zeros(N_DIAGNOSTICS)
    truth = plant.as_array()
    keep = range(0, n, every)
    out: dict[str, list[np.ndarray]] = {k: [] for k in ("f", "f_hat", "G", "G_hat")}
    error = 0.0
    for k in range(n):
        x, r = np.ascontiguousarray(run.states[k]), np.ascontiguousarray(run.reference[k])
        if k % every == 0:
            _, theta, w = controller.split_state(z)
            xi = controller.grid.basis(x)
            f, G = drift_and_gain(x, truth)
            out["f"].append(f)
            out["G"].append(G)
            out["f_hat"].append(theta @ xi)
            out["G_hat"].append(w @ xi)
        kernel(k * 1e-3, 1e-3, x, r, z, p, u, diag)
        error = max(
            error, float(np.max(np.abs(u - run.inputs[k]))), abs(diag[2] - run.adaptation[k, 0])
        )
    tail = run.time[:n] >= T / 2
    e = run.reference[:n, :2] - run.states[:n, :2]
    rms = float(np.sqrt(np.mean(e[tail] ** 2))) if run.success else float("nan")
    return Replay(
        t=run.time[list(keep)],
        f=np.array(out["f"]),
        f_hat=np.array(out["f_hat"]),
        G=np.array(out["G"]),
        G_hat=np.array(out["G_hat"]),
        tail_rms=rms,
        success=bool(run.success),
        max_replay_error=error,
    )


def width_sweep(
    widths: tuple[float, ...] = (1.0, 0.3, 0.1),
    reference_scale: float = 1e4,
    m1_factors: tuple[float, ...] = (1.0, 2.0),
    T: float = 20.0,
) -> list[dict[str, float]]:
    """Membership width σ × plant, adaptation on (γ‖ξ‖² matched) and off.

    Parameters
    ----------
    widths : tuple of float, optional
        The membership widths σ (default ``(1.0, 0.3, 0.1)``).
    reference_scale : float, optional
        ``adaptation_scale`` at σ = 1 whose γ‖ξ‖² every width is matched to (default 1e4);
        ‖ξ‖² is averaged over the states of :func:`paper_trajectory`.
    m1_factors : tuple of float, optional
        Factors on the plant's m1, one true plant each (default ``(1.0, 2.0)``: nominal and
        mismatched).
    T : float, optional
        Duration of every run, s (default 20).

    Returns
    -------
    list of dict
        Keys ``sigma``, ``m1_factor``, ``scale`` (adaptation_scale used), ``rms_on``,
        ``rms_off`` (tail RMS, rad, NaN if failed), ``f_error`` (RMS(f − f̂)/RMS(f), mean of
        the two outputs), ``max_f_hat``, ``T`` (the runs' duration, s) and
        ``reference_scale``.
    """
    states = paper_trajectory(T)
    base = xi_norm2(afsmc(), states)
    rows = []
    for sigma in widths:
        scale = reference_scale * base / xi_norm2(afsmc(membership_width=sigma), states)
        for m1 in m1_factors:
            plant = NOMINAL.scaled(m1=m1)
            on = replay(afsmc(membership_width=sigma, adaptation_scale=scale), plant, T)
            off = replay(afsmc(membership_width=sigma, adaptation_scale=0.0), plant, T, every=10**9)
            rows.append(
                {
                    "sigma": sigma,
                    "m1_factor": m1,
                    "scale": scale,
                    "rms_on": on.tail_rms,
                    "rms_off": off.tail_rms,
                    "f_error": float(on.relative_error().mean()),
                    "max_f_hat": float(np.max(np.abs(on.f_hat))),
                    "T": float(T),
                    "reference_scale": float(reference_scale),
                }
            )
    return rows
