"""The paper's §6 case: every controller on it, its metrics table and its data files.

§6: the nominal pendulum (m0 = 1 kg, m1 = 0.5 kg, l = 0.5 m), q(0) = (0.2, 0.2) rad,
q̇(0) = 0, the printed reference q_d1 = (π/15) sin t, q_d2 = (π/10) cos t, 20 s, the
controller at Ts = 1 ms. Every registered controller runs the same case
(:func:`run_paper_case`); :func:`write_paper_data` writes ``metrics.csv``,
``timeseries.parquet`` and ``manifest.json``. The figures (Fig. 4–7) are drawn by
:mod:`reports.assemble.paper_figures`; ``afsmc-study paper`` (:mod:`afsmc_study.paper`) does both.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from afsmc.plant import NOMINAL
from afsmc.registry import available_controllers, make_controller
from afsmc.signals.reference import PAPER_REFERENCE
from study.sim.metrics import METRIC_COLUMNS, compute_metrics
from study.sim.result import SimulationResult
from study.sim.simulator import SimulationSettings, simulate
from study.store.provenance import provenance

__all__ = [
    "PAPER_X0",
    "SUMMARY_COLUMNS",
    "paper_manifest",
    "paper_metrics",
    "run_paper_case",
    "write_paper_data",
]

PAPER_X0 = (0.2, 0.2, 0.0, 0.0)
"""Initial state of §6: q(0) = (0.2, 0.2) rad, q̇(0) = 0."""

SUMMARY_COLUMNS = (
    "controller",
    "success",
    "rms_tail_q1",
    "rms_tail_q2",
    "max_abs_err_tail",
    "u_peak",
    "u_tv",
    "u_energy",
)
"""The columns printed by ``afsmc-study paper``, and the first of ``metrics.csv``."""


def run_paper_case(
    controllers: list[str] | None = None, T: float = 20.0, Ts: float = 1e-3
) -> dict[str, SimulationResult]:
    """Run §6 for each controller (default: every registered one, AFSMC first).

    Parameters
    ----------
    controllers : list of str, optional
        Registered controller names.
    T, Ts : float
        Duration and sample period, s.

    Returns
    -------
    dict
        Controller name → result.
    """
    names = controllers or ["afsmc"] + [n for n in available_controllers() if n != "afsmc"]
    settings = SimulationSettings(T=T, Ts=Ts)
    return {
        name: simulate(
            make_controller(name), NOMINAL, PAPER_X0, settings=settings, reference=PAPER_REFERENCE
        )
        for name in names
    }


def paper_metrics(results: Mapping[str, SimulationResult]) -> pd.DataFrame:
    """One row of :func:`study.sim.metrics.compute_metrics` per controller.

    Parameters
    ----------
    results : mapping
        Controller name → result of :func:`run_paper_case`.

    Returns
    -------
    DataFrame
        Columns ``controller``, then :data:`SUMMARY_COLUMNS`, then the other metrics of
        :data:`study.sim.metrics.METRIC_COLUMNS`.
    """
    rows = [{"controller": name, **compute_metrics(r)} for name, r in results.items()]
    first = list(SUMMARY_COLUMNS)
    return pd.DataFrame(rows)[first + [c for c in METRIC_COLUMNS if c not in first]]


def paper_manifest(results: Mapping[str, SimulationResult], T: float, Ts: float) -> dict[str, Any]:
    """The case, plant, reference, each controller's description and the provenance.

    Parameters
    ----------
    results : mapping
        Controller name → result of :func:`run_paper_case`.
    T, Ts : float
        Duration and sample period the case ran with, s.

    Returns
    -------
    dict
        JSON-ready (``default=str``) contents of ``manifest.json``.
    """
    return {
        "case": "paper §6",
        "T": T,
        "Ts": Ts,
        "x0": list(PAPER_X0),
        "plant": vars(NOMINAL),
        "reference": vars(PAPER_REFERENCE),
        "controllers": {name: make_controller(name).describe() for name in results},
        **provenance(),
    }


def write_paper_data(
    results: Mapping[str, SimulationResult], out: str | Path, T: float, Ts: float
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Write ``metrics.csv``, ``timeseries.parquet`` and ``manifest.json`` into ``out``.

    Parameters
    ----------
    results : mapping
        Controller name → result of :func:`run_paper_case`.
    out : str or Path
        Output folder (created if needed).
    T, Ts : float
        Duration and sample period the case ran with, s (recorded in the manifest).

    Returns
    -------
    table : DataFrame
        The metrics (:func:`paper_metrics`), as written to ``metrics.csv``.
    series : dict
        Controller name → :meth:`SimulationResult.to_pandas`, as stacked into
        ``timeseries.parquet`` (with a ``controller`` column).
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    table = paper_metrics(results)
    table.to_csv(folder / "metrics.csv", index=False)
    series = {name: r.to_pandas() for name, r in results.items()}
    frames = [df.assign(controller=name) for name, df in series.items()]
    pd.concat(frames, ignore_index=True).to_parquet(folder / "timeseries.parquet")
    manifest = paper_manifest(results, T, Ts)
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2, default=str) + "\n")
    return table, series
